/*
 * The external names of models/native (the physics, ranges.c, controller_ports.c): the code
 * is written with the plain names (plant_step), which these macros make mgl_plant_step, or
 * <prefix>plant_step when the build gives the FMU a prefix (-DFMI2_FUNCTION_PREFIX=<Model>_
 * or -DFMI3_FUNCTION_PREFIX=<Model>_, which the FMI headers also put before every fmi2/fmi3
 * function). So none of ours meets another library's name (lcp, plan, rotation), and two of
 * our FMUs' sources link into one binary, each with its prefix (tests/test_native_prefix.py,
 * which also finds a name missing here). Every header of src/ includes this one.
 */
#ifndef NAMES_H
#define NAMES_H

#if defined(FMI2_FUNCTION_PREFIX)
#define MGL_NAME(name) MGL_PASTE(FMI2_FUNCTION_PREFIX, name)
#elif defined(FMI3_FUNCTION_PREFIX)
#define MGL_NAME(name) MGL_PASTE(FMI3_FUNCTION_PREFIX, name)
#else
#define MGL_NAME(name) mgl_##name
#endif
#define MGL_PASTE(a, b) MGL_PASTE2(a, b)
#define MGL_PASTE2(a, b) a##b

/* commutation.c */
#define coil_currents MGL_NAME(coil_currents)

/* controller.c */
#define desired_gap_init MGL_NAME(desired_gap_init)
#define false_gap_init MGL_NAME(false_gap_init)
#define logic_currents MGL_NAME(logic_currents)
#define logic_force_command MGL_NAME(logic_force_command)
#define logic_saturated MGL_NAME(logic_saturated)
#define logic_update MGL_NAME(logic_update)

/* domain.c */
#define domain_coil_outline MGL_NAME(domain_coil_outline)
#define domain_current_error MGL_NAME(domain_current_error)
#define domain_state_error MGL_NAME(domain_state_error)

/* dynamics.c */
#define corner_gap MGL_NAME(corner_gap)
#define corner_row MGL_NAME(corner_row)
#define lcp MGL_NAME(lcp)
#define mass_terms MGL_NAME(mass_terms)
#define mechanical_energy MGL_NAME(mechanical_energy)
#define mover_coil_outputs MGL_NAME(mover_coil_outputs)
#define mover_contact_force MGL_NAME(mover_contact_force)
#define mover_derivative MGL_NAME(mover_derivative)
#define mover_hold_currents MGL_NAME(mover_hold_currents)
#define mover_init MGL_NAME(mover_init)
#define mover_lift MGL_NAME(mover_lift)
#define mover_set_friction MGL_NAME(mover_set_friction)
#define mover_set_mass MGL_NAME(mover_set_mass)
#define mover_step MGL_NAME(mover_step)
#define mover_twist MGL_NAME(mover_twist)

/* electrics.c */
#define check_loop_options MGL_NAME(check_loop_options)
#define check_mover_inductance MGL_NAME(check_mover_inductance)
#define current_loop_coil_step MGL_NAME(current_loop_coil_step)
#define current_loop_control MGL_NAME(current_loop_control)
#define current_loop_couple MGL_NAME(current_loop_couple)
#define current_loop_init MGL_NAME(current_loop_init)
#define current_loop_inductance_inverse MGL_NAME(current_loop_inductance_inverse)
#define current_loop_substeps MGL_NAME(current_loop_substeps)
#define current_rate MGL_NAME(current_rate)
#define inductance_matrix MGL_NAME(inductance_matrix)
#define invert MGL_NAME(invert)
#define unit_coupling MGL_NAME(unit_coupling)

/* limits.c */
#define check_limit MGL_NAME(check_limit)
#define limit_command MGL_NAME(limit_command)

/* observer.c */
#define attitude_patterns MGL_NAME(attitude_patterns)
#define coil_weights MGL_NAME(coil_weights)
#define d_current MGL_NAME(d_current)
#define flux_height MGL_NAME(flux_height)
#define flux_init MGL_NAME(flux_init)
#define flux_update MGL_NAME(flux_update)
#define flux_v_hat MGL_NAME(flux_v_hat)
#define flux_z_hat MGL_NAME(flux_z_hat)
#define obs_adc_read MGL_NAME(obs_adc_read)
#define observer_check MGL_NAME(observer_check)
#define observer_init MGL_NAME(observer_init)
#define observer_reset MGL_NAME(observer_reset)
#define observer_set_position MGL_NAME(observer_set_position)
#define observer_update MGL_NAME(observer_update)
#define quintic_at MGL_NAME(quintic_at)
#define quintic_init MGL_NAME(quintic_init)
#define quintic_jerk MGL_NAME(quintic_jerk)

/* params.c */
#define check_finite MGL_NAME(check_finite)
#define check_non_negative MGL_NAME(check_non_negative)
#define check_non_zero MGL_NAME(check_non_zero)
#define check_positive MGL_NAME(check_positive)
#define motor_B0 MGL_NAME(motor_B0)
#define motor_k MGL_NAME(motor_k)
#define motor_params_check MGL_NAME(motor_params_check)
#define motor_params_set_models MGL_NAME(motor_params_set_models)
#define repr_double MGL_NAME(repr_double)

/* plant.c */
#define plant_T_magnet MGL_NAME(plant_T_magnet)
#define plant_contact MGL_NAME(plant_contact)
#define plant_domain_error MGL_NAME(plant_domain_error)
#define plant_init MGL_NAME(plant_init)
#define plant_options_default MGL_NAME(plant_options_default)
#define plant_step MGL_NAME(plant_step)
#define plant_step_error MGL_NAME(plant_step_error)

/* plant_me.c */
#define plant_me_currents MGL_NAME(plant_me_currents)
#define plant_me_derivatives MGL_NAME(plant_me_derivatives)
#define plant_me_event_update MGL_NAME(plant_me_event_update)
#define plant_me_indicators MGL_NAME(plant_me_indicators)
#define plant_me_init MGL_NAME(plant_me_init)
#define plant_me_next_sample MGL_NAME(plant_me_next_sample)
#define plant_me_outputs MGL_NAME(plant_me_outputs)
#define plant_me_support_error MGL_NAME(plant_me_support_error)

/* power.c */
#define SENSING_DEFAULTS MGL_NAME(SENSING_DEFAULTS)
#define adc_convert MGL_NAME(adc_convert)
#define adc_init MGL_NAME(adc_init)
#define adc_lsb MGL_NAME(adc_lsb)
#define adc_read MGL_NAME(adc_read)
#define inductive_power MGL_NAME(inductive_power)
#define lift_power MGL_NAME(lift_power)
#define power_meter_init MGL_NAME(power_meter_init)
#define power_meter_init_sensing MGL_NAME(power_meter_init_sensing)
#define power_meter_measure MGL_NAME(power_meter_measure)
#define power_meter_measure_h MGL_NAME(power_meter_measure_h)
#define quantise MGL_NAME(quantise)
#define reading_offsets_apply MGL_NAME(reading_offsets_apply)
#define reading_offsets_init MGL_NAME(reading_offsets_init)

/* noise.c */
#define error_stream_draw MGL_NAME(error_stream_draw)
#define error_stream_init MGL_NAME(error_stream_init)
#define sfc64_next MGL_NAME(sfc64_next)
#define sfc64_seed MGL_NAME(sfc64_seed)

/* strategy.c */
#define check_conditions MGL_NAME(check_conditions)
#define max_power MGL_NAME(max_power)
#define plan MGL_NAME(plan)
#define power_accuracy MGL_NAME(power_accuracy)
#define rise_power MGL_NAME(rise_power)

/* thermal.c */
#define check_thermal_options MGL_NAME(check_thermal_options)
#define kf_scale MGL_NAME(kf_scale)
#define resistance_at MGL_NAME(resistance_at)
#define thermal_rate MGL_NAME(thermal_rate)
#define thermal_step MGL_NAME(thermal_step)

/* wrench.c */
#define geometry_init MGL_NAME(geometry_init)
#define rotation MGL_NAME(rotation)
#define wrench_basis MGL_NAME(wrench_basis)
#define wrench_held MGL_NAME(wrench_held)
#define wrench_model_basis MGL_NAME(wrench_model_basis)
#define wrench_model_currents MGL_NAME(wrench_model_currents)
#define wrench_model_held MGL_NAME(wrench_model_held)
#define wrench_model_tilt_held MGL_NAME(wrench_model_tilt_held)
#define wrench_model_tilt_wrench MGL_NAME(wrench_model_tilt_wrench)
#define wrench_model_init MGL_NAME(wrench_model_init)
#define wrench_model_matrix MGL_NAME(wrench_model_matrix)
#define wrench_phases MGL_NAME(wrench_phases)

/* ../controller_ports.c */
#define ports_commutation MGL_NAME(ports_commutation)
#define ports_step MGL_NAME(ports_step)

/* ../ranges.c */
#define check_choices MGL_NAME(check_choices)
#define check_ranges MGL_NAME(check_ranges)

#endif
