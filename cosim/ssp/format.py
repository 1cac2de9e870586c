"""What an SSP 1.0 package is made of, for cosim's export (export.py) and import
(read.py): the XML namespaces, the FMU component type, and cosim's own annotation."""

from __future__ import annotations

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
COSIM_NS = "urn:cosim:ssp-annotation"
ANNOTATION_TYPE = "org.cosim.experiment"   # step size, algorithm, order, events, parameter set
PARAMETER_SET = "scenario"  # name of the parameter set holding the scenario's values
FMU_MIME = "application/x-fmu-sharedlibrary"

# OMSimulator's vendor annotation: its SSP import takes the kind of a system (co-simulation:
# "weakly coupled", stepped by its fixed-step master "oms-ma") only from this annotation, and
# matches the element names with the prefix "oms:" literally, so the prefix is part of the form.
OMS_PREFIX = "oms"
OMS_NS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
OMS_ANNOTATION_TYPE = "org.openmodelica"
OMS_MASTER = "oms-ma"
