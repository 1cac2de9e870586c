/*
 * Feedthrough: for every FMI 3 type T (Float32 .. UInt64, Boolean, String, Binary) an input
 * T_input whose value the output T_output equals at all times (direct feedthrough: also
 * right after an fmi3Set, without a step), and a fixed parameter T_parameter.
 */
#include <stdlib.h>
#include <string.h>

#include "model.h"

size_t model_state_size(void) { return 0; }

#define COPY(field, name) ((m)->field[IX_##name##_output] = (m)->field[IX_##name##_input])

void model_inputs_changed(Instance *m) {
    char *s;
    fmi3Byte *b;
    size_t n;
    COPY(f32, Float32);
    COPY(f64, Float64);
    COPY(i8, Int8);
    COPY(u8, UInt8);
    COPY(i16, Int16);
    COPY(u16, UInt16);
    COPY(i32, Int32);
    COPY(u32, UInt32);
    COPY(i64, Int64);
    COPY(u64, UInt64);
    COPY(b, Boolean);
    if (strcmp(m->str[IX_String_output], m->str[IX_String_input]) != 0) {
        n = strlen(m->str[IX_String_input]) + 1;
        if ((s = malloc(n)) != NULL) {
            memcpy(s, m->str[IX_String_input], n);
            free(m->str[IX_String_output]);
            m->str[IX_String_output] = s;
        } else {
            fmu_error(m, "String_output: out of memory (it keeps its old value)");
        }
    }
    n = m->bin_size[IX_Binary_input];
    if (n != m->bin_size[IX_Binary_output] ||
        (n && memcmp(m->bin[IX_Binary_output], m->bin[IX_Binary_input], n) != 0)) {
        if ((b = malloc(n ? n : 1)) != NULL) {
            if (n) memcpy(b, m->bin[IX_Binary_input], n);
            free(m->bin[IX_Binary_output]);
            m->bin[IX_Binary_output] = b;
            m->bin_size[IX_Binary_output] = n;
        } else {
            fmu_error(m, "Binary_output: out of memory (it keeps its old value)");
        }
    }
}

int model_exit_initialization(Instance *m) {
    model_inputs_changed(m);
    return 0;
}

int model_do_step(Instance *m, double t, double h, Step *s) {
    (void)t; (void)h; (void)s;
    model_inputs_changed(m);
    return 0;
}
