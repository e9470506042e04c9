"""Every "holds", "equals", "exact" or "exactly" in a docstring of the package or in the README, and
the test that fails if it stops being true (``tests/test_claims.py`` keeps this list complete).

Each entry is ``(fragment, evidence)``: ``fragment`` identifies the line(s) in that file (a substring);
``evidence`` is a tuple of test ids (``"path::test_name"``), or ``TERM + reason`` where the word is not
a claim (a verb, "holds its state"; a name, "the exact K(jω)" as the reference something is compared
with), still with the test that exercises it where there is one.
"""

from __future__ import annotations

TERM = "term: "

CL = "tests/reset/test_closedloop.py::"
EL = "tests/reset/test_elements.py::"

T_MARGINS = "tests/frequency/test_margins.py::test_margins_match_python_control"
T_FPI_MARGINS = "tests/frequency/test_margins.py::test_vehicle_fpi_margins_independent"
T_EXACT_FRAC = "tests/models/test_transfer.py::test_exact_fractional_values"
T_SPECS = "tests/design/test_spec_consistency.py::test_specs_equal_the_analysis_they_restate"
T_PEAK = "tests/frequency/test_closed_loop.py::test_peak_gain_of_a_resonance_is_the_closed_form"
T_PEAK_LIMITS = "tests/frequency/test_closed_loop.py::test_peak_gain_limits_and_bands"
T_PEAK_DELAY = (
    "tests/frequency/test_closed_loop.py::test_closed_loop_peak_of_a_delayed_loop_is_a_dense_maximum"
)
T_Q_LIMITS = "tests/design/test_quadratic.py::test_limits_are_analytic"
T_Q_FPI = "tests/design/test_quadratic.py::test_vehicle_paper_fpi_exact_value"
T_Q_ONE = "tests/design/test_quadratic.py::test_one_subsystem_holds_trivially"
T_Q_FAR = "tests/design/test_quadratic.py::test_phase_is_continued_far_from_its_low_frequency_anchor"
T_TUNE_ONE = "tests/design/test_tuning_cases.py::test_tune_every_family_on_1_2_and_5_plants"
T_OUST_INT = "tests/approximation/test_oustaloup.py::test_integer_systems_are_exact"
T_OUST_WHOLE = "tests/approximation/test_oustaloup.py::test_approximate_whole_system"
T_DEFAULT_ACC = (
    "tests/discrete/test_default_accuracy.py::test_default_follows_every_family_within_1_db_and_3_deg"
)
T_METHOD_CLAIMS = "tests/discrete/test_discrete.py::test_every_method_meets_its_claim_on_powers"
T_C_RESET = "tests/discrete/test_discrete.py::test_generated_c_matches_reset_simulate"
T_GL_BOUND = "tests/discrete/test_discrete.py::test_gl_memory_bound_is_the_exact_sum_of_the_dropped_taps"
T_RESTART_KEEP_DISC = "tests/discrete/test_discrete.py::test_restart_and_keep_of_an_integer_order_reset_state"
T_ARGUMENT = "tests/frequency/test_stability.py::test_matignon_and_argument_principle_agree"
T_NONCOMM = "tests/frequency/test_stability.py::test_non_commensurate_uses_argument_principle"
T_ROUTH = "tests/frequency/test_stability.py::test_routh_counts_equal_the_roots"
T_NEUTRAL = "tests/frequency/test_closed_loop.py::test_neutral_and_advanced_delayed_loops"
T_DELAY_CL = "tests/frequency/test_closed_loop.py::test_delayed_loop_stable_exactly_below_its_critical_gain"
T_CROSS_HELD = "tests/hybrid/test_events.py::test_crossing_fires_once_and_ignores_values_held_at_zero"
T_K_R = "tests/hybrid/test_simulate.py::test_reset_to_k_r_does_not_refire"
T_INT_RESET = "tests/hybrid/test_simulate.py::test_integer_reset_loop_against_independent_reference"
T_LIN_EXACT = "tests/hybrid/test_simulate.py::test_linear_loop_integer_exact"
T_LTI_INSTANTS = "tests/hybrid/test_flows.py::test_lti_steps_end_exactly_on_scheduled_instants"
T_ALG_LOOP = "tests/hybrid/test_loop.py::test_algebraic_loop_through_direct_feedthrough"
T_MEM_INT = "tests/hybrid/test_simulate.py::test_memory_semantics_agree_for_integer_plant"
T_RESTART_ML = "tests/hybrid/test_simulate.py::test_restart_segments_against_piecewise_mittag_leffler"
T_KEEP_OUST = (
    "tests/hybrid/test_memory.py::test_keep_agrees_with_a_wide_oustaloup_filter_and_differs_from_restart"
)
T_RR = "tests/hybrid/test_memory.py::test_reset_restart_expands_only_non_reset_fractional_states"
T_RR_PLANT = "tests/hybrid/test_simulate.py::test_reset_restart_keeps_plant_memory"
T_COMPILED = "tests/discrete/test_sampled.py::test_the_compiled_sampled_loop_is_the_event_loop"
T_COMPILED_PC = (
    "tests/discrete/test_sampled.py::test_the_compiled_sampled_loop_is_python_controls_discrete_closed_loop"
)
T_STEPPED = "tests/discrete/test_sampled.py::test_a_stepped_sampled_reset_loop_is_the_event_loop"
T_SUPERPOSED = "tests/discrete/test_sampled.py::test_a_sampled_fractional_plant_by_superposition_converges_at_second_order"  # noqa: E501
T_HELD = "tests/discrete/test_sampled.py::test_first_sample_at_zero_and_the_output_is_held"
T_DIVERGE = "tests/hybrid/test_simulate.py::test_divergence_stops_the_run_with_a_flag"
T_MAXDEV = "tests/report/test_rows.py::test_pci_max_deviation_and_limit_cycle_rows"
T_REACH = "tests/test_hardening.py::test_first_reach_does_not_depend_on_rounding_at_the_reference"
T_CYCLE = "tests/test_metrics.py::test_the_detected_cycle_matches_the_exact_poincare_map"
T_FPI_PI = "tests/models/test_transfer.py::test_fpi_with_unit_order_is_exactly_pi"
T_FAMILIES = "tests/models/test_transfer.py::test_controller_families_values"
T_CANON = "tests/models/test_transfer.py::test_canonical_form_equal_systems_compare_equal"
T_ROUND_TRIP = "tests/models/test_parser.py::test_print_parse_round_trip"
T_REALIZE = "tests/timesim/test_solver.py::test_realize_matches_frequency_response"
T_TO_CONTROL = "tests/models/test_transfer.py::test_to_control_round_trip"
T_PROB = "tests/sweep/test_sweep.py::test_grid_gives_a_dataset_and_cases_depend_only_on_seed_and_index"
T_FORCED = "tests/report/test_rows.py::test_vehicle_forced_gains"
T_BOUNDARY = "tests/report/test_independent.py::test_servo_retuning_boundary_is_computed"
T_DF_MARGINS = "tests/reset/test_reset_analysis.py::test_df_margins_of_pi_plus_ci_match_a_direct_computation"
T_CIA_QUAD = "tests/reset/test_reset_analysis.py::test_cialpha_closed_form_against_direct_quadrature"
T_KEEP_DF = (
    "tests/reset/test_reset_analysis.py::test_keep_memory_df_is_the_papers_formula_read_as_a_reciprocal"
)
T_KEEP_H = "tests/reset/test_reset_analysis.py::test_keep_memory_higher_harmonics"
T_KEEP_DF_SIM = "tests/report/test_rows.py::test_keep_df_of_ci_alpha_is_simulated_to_1e_minus_4"
T_PICI_SUM = "tests/reset/test_reset_analysis.py::test_pi_ci_describing_function_is_sum_of_parts"
T_POINCARE = "tests/reset/test_reset_analysis.py::test_poincare_clegg_cycle_matches_analytic_and_simulation"
T_POINCARE_PZT = "tests/reset/test_reset_analysis.py::test_poincare_pzt_pci_cycle_matches_simulation"
T_POINCARE_CLEGG_EXACT = "tests/reset/test_exact_analysis.py::test_the_clegg_period_is_exact_to_round_off"
T_ANALYZE_POINCARE = "tests/test_metrics.py::test_the_cli_reports_the_cycle_and_the_poincare_analysis"
T_STUDY_RESET = "tests/scenario/test_study.py::test_reset_loop_limit_cycle_is_harmonic_balance_and_linear_results_are_refused"  # noqa: E501
T_STUDY_ONE = "tests/scenario/test_study.py::test_one_plant_quadratic_verdict_is_its_closed_loop_stability"
T_STUDY_Q = "tests/scenario/test_study.py::test_quadratic_of_a_switched_loop_is_quadratic_stability"
T_HBETA_INTERVAL = "tests/reset/test_exact_analysis.py::test_hbeta_beta_lies_in_the_interval_computed_from_the_transfer_function"  # noqa: E501
T_FEASIBLE = (
    "tests/reset/test_exact_analysis.py::test_feasible_betas_is_exactly_the_set_meeting_every_constraint"
)
T_HBETA_SCAN = "tests/reset/test_exact_analysis.py::test_hbeta_verdict_on_higher_order_plants_agrees_with_a_scan_of_the_transfer_function"  # noqa: E501
T_GENERAL_JUMP = "tests/hybrid/test_simulate.py::test_general_reset_jumps_u_to_feedforward_value"
T_LTI_PC = "tests/timesim/test_solver.py::test_integer_order_matches_python_control"
T_TRAP_EXP = "tests/timesim/test_solver.py::test_integer_order_trapezoid_matches_matrix_exponential"
T_IMPULSE = "tests/timesim/test_solver.py::test_impulse_of_transfer_function"
T_ML = "tests/timesim/test_solver.py::test_relaxation_against_mittag_leffler"
T_FOLD = "tests/timesim/test_fft.py::test_the_folded_scale_is_exact_at_powers_of_two"
T_REFINED = "tests/timesim/test_startup.py::test_refined_block_equals_the_block_in_40_digits"
T_VIRTUAL = "tests/timesim/test_history.py::test_virtual_starting_source_equals_lubichs_starting_weights"
T_KEEP_ORDER = (
    "tests/hybrid/test_memory.py::test_keep_matches_the_mittag_leffler_superposition_with_its_order"
)
T_TWO_SAMPLES = (
    "tests/timesim/test_history.py::test_two_virtual_samples_of_a_constant_kernel_are_the_least_squares_ones"
)
T_FACTORED = "tests/timesim/test_history.py::test_factored_starting_weights_equal_the_full_matrix"
T_POWERS = "tests/timesim/test_history.py::test_far_weights_are_correctly_rounded_to_a_few_ulp"
T_ORDER2 = "tests/timesim/test_history.py::test_many_starting_exponents_converge_at_order_two"
T_CONV = "tests/timesim/test_solver.py::test_convergence_order"
T_EVENT_GRID = "tests/hybrid/test_flows.py::test_keep_event_on_a_grid_point"
T_PARTIAL_KEEP = "tests/hybrid/test_simulate.py::test_partial_reset_keeps_non_reset_states_exactly"
T_LONG = "tests/hybrid/test_long_runs.py::test_every_policy_around_powers_of_two"
T_README = "tests/test_readme.py::test_readme_snippets_print_what_their_comments_say"
T_ROWS_VEH = "tests/report/test_rows.py::test_vehicle_printed_controllers_on_g1"
T_FIRST_ORDER_DF = "tests/reset/test_df_simulation.py::test_clegg_and_first_order_reset_element_closed_forms"
T_DF_SIM = "tests/reset/test_df_simulation.py::test_integer_order_closed_form_equals_simulation"

CLAIMS: dict[str, list[tuple[str, tuple[str, ...] | str]]] = {
    "src/frachybrid/__init__.py": [
        (
            "exact frequency response",
            (T_EXACT_FRAC, "tests/models/test_transfer.py::test_freqresp_matches_python_control"),
        ),
    ],
    "src/frachybrid/app/__init__.py": [
        (
            "it never holds the listening socket",
            (
                "tests/app/test_app_process.py::test_a_stop_signal_ends_the_server_and_its_worker_and_frees_the_port",
            ),
        ),
    ],
    "src/frachybrid/app/design.py": [
        (
            "never holds the listening socket",
            (
                "tests/app/test_app_process.py::test_a_stop_signal_ends_the_server_and_its_worker_and_frees_the_port",
            ),
        ),
    ],
    "src/frachybrid/approximation/oustaloup.py": [
        ("the integer part is exact", (T_OUST_INT,)),
        ("(exact integrators)", (T_OUST_INT,)),
        ("series with an exact inverse", (T_OUST_WHOLE,)),
        ("The realisation is exact given the", (T_OUST_WHOLE,)),
        (
            "The exact system.",
            TERM + "names the reference system (tests/approximation/test_oustaloup.py::test_band_error)",
        ),
    ],
    "src/frachybrid/design/quadratic.py": [
        ("from the exact ``ω → 0``", (T_Q_LIMITS, T_Q_FAR)),
        ("Exact limits as", (T_Q_LIMITS,)),
        ("condition holds trivially", (T_Q_ONE,)),
        ("and their exact limits", (T_Q_LIMITS,)),
        ("curve's exact ``ω → 0``", (T_Q_FAR,)),
        ("whole turns are summed exactly", (T_Q_FAR,)),
        ("note`` says the condition holds", (T_Q_ONE,)),
    ],
    "src/frachybrid/design/specs.py": [
        ("The exact value on the *worst* subsystem", (T_SPECS,)),
        ("when the spec holds", TERM + "defines the residual's sign (tests/design/test_spec_consistency.py)"),
        ("and equals it wherever both are", (T_SPECS,)),
        ("the exact peaks of ``|S|``", (T_SPECS, T_PEAK)),
        (
            "when an inequality holds",
            TERM + "defines the residual's sign (tests/design/test_spec_consistency.py)",
        ),
        ("quadratic stability holds trivially", (T_TUNE_ONE,)),
        ("where the exact value differs", TERM + "an extension rule for subclasses"),
        (
            "gain crossover it equals ``fh.margins",
            (T_SPECS, "tests/design/test_spec_consistency.py::test_the_issue_case_unstable_plant"),
        ),
        ("gives the exact ``sup |S|``", (T_SPECS,)),
        ("gives the exact ``sup |T|``", (T_SPECS,)),
        ("the note says the condition holds", (T_TUNE_ONE,)),
        (
            "Every spec evaluated exactly",
            (
                T_SPECS,
                "tests/design/test_spec_consistency.py::test_an_unstable_closed_loop_has_no_phase_margin",
            ),
        ),
        ("Exact value on the worst subsystem", (T_SPECS,)),
        ("Exact ``sup |S|``", (T_SPECS,)),
        ("Exact ``sup |T|``", (T_SPECS,)),
        (
            "Central difference of the exact phase",
            TERM
            + "names the phase it differentiates (tests/design/test_tuning.py::test_more_specs_evaluate)",
        ),
        ("giving exactly 0", (T_SPECS,)),
    ],
    "src/frachybrid/design/tuning.py": [
        (
            "evaluated exactly",
            ("tests/design/test_tuning_cases.py::test_tune_every_family_on_1_2_and_5_plants",),
        ),
        ("its ``note`` says the condition holds trivially", (T_TUNE_ONE,)),
    ],
    "src/frachybrid/discrete/codegen.py": [
        ("exactly as :class:`~frachybrid.discrete.reset.DiscreteResetController` runs", (T_C_RESET,)),
    ],
    "src/frachybrid/discrete/controller.py": [
        ("from the exact ``K(jω)`` over a band", TERM + "names the reference (" + T_DEFAULT_ACC + ")"),
        ("exact integer part by the prewarped Tustin operator", (T_METHOD_CLAIMS,)),
        (
            "(exact at the prewarp frequency ``ω_p``, rad/s)",
            (
                "tests/discrete/test_discrete.py::test_prewarped_tustin_matches_python_control",
                T_METHOD_CLAIMS,
            ),
        ),
        ("integer part exact, fractional by CFE", (T_METHOD_CLAIMS,)),
        (
            "and the exact inverse of the biproper",
            ("tests/discrete/test_discrete.py::test_sos_and_control_exports_match_the_frequency_response",),
        ),
        ("error against the exact ``K(jω)``", TERM + "names the reference (" + T_DEFAULT_ACC + ")"),
    ],
    "src/frachybrid/discrete/methods.py": [
        ("(the convergent equals", (T_METHOD_CLAIMS,)),
        ("computed from the exact Taylor series", (T_METHOD_CLAIMS,)),
        ("Tustin is then exact to", (T_DEFAULT_ACC,)),
        ("exact for an error signal held at", (T_GL_BOUND,)),
    ],
    "src/frachybrid/discrete/reset.py": [
        ('"restart"`` holds the pending', (T_RESTART_KEEP_DISC,)),
    ],
    "src/frachybrid/frequency/peaks.py": [
        ("exact limit is taken from the lowest", (T_PEAK_LIMITS,)),
        ("exact magnitudes as", (T_PEAK_LIMITS,)),
        ("(then it is exact)", (T_PEAK_DELAY,)),
    ],
    "src/frachybrid/frequency/response.py": [
        ("anchored to the exact low-frequency asymptote", (T_Q_FAR, T_MARGINS)),
    ],
    "src/frachybrid/frequency/stability.py": [
        ("then holds on the tail of the axis", (T_NEUTRAL, T_DELAY_CL)),
    ],
    "src/frachybrid/models/stability.py": [
        ("replaced by the exact asymptotes", (T_ARGUMENT, T_NONCOMM)),
        (
            "which the exact end asymptotes of",
            ("tests/frequency/test_stability.py::test_orders_of_1e_4_and_extreme_coefficients",),
        ),
        ("of the real polynomial ``coeffs`` (highest power first), counted exactly", (T_ROUTH,)),
        ("by Routh's array in rational arithmetic (the floats are exact rationals)", (T_ROUTH,)),
    ],
    "src/frachybrid/hybrid/events.py": [
        ("an indicator held exactly at zero by a reset", (T_CROSS_HELD, T_K_R)),
        ("bisection on the exact flow for integer-order loops", (T_INT_RESET,)),
        (
            "fires at the first step where it holds",
            ("tests/hybrid/test_simulate.py::test_predicate_reset_and_callable_map",),
        ),
    ],
    "src/frachybrid/hybrid/compiled_events.py": [
        (
            "exactly as the",
            ("tests/hybrid/test_compiled_events.py::test_the_compiled_path_gives_the_python_paths_run",),
        ),
    ],
    "src/frachybrid/hybrid/zeno.py": [
        (
            "only a window it cannot clear is tested exactly",
            (
                "tests/hybrid/test_compiled_events.py::test_batch_zeno_screening_finds_what_each_event_finds",
                "tests/hybrid/test_compiled_events.py::test_the_compiled_path_gives_the_python_paths_run",
            ),
        ),
    ],
    "src/frachybrid/hybrid/flows.py": [
        ("exact first-order-hold matrix exponential", (T_LIN_EXACT, T_INT_RESET)),
        (
            "located by bisection on the exact",
            (T_INT_RESET, "tests/timesim/test_dyadic.py::test_dyadic_states_are_the_exact_flow"),
        ),
        ("Exact integer-order flow", (T_LIN_EXACT,)),
        (
            "Bisection on the exact flow for linear crossings",
            (T_INT_RESET, "tests/timesim/test_dyadic.py::test_dyadic_states_are_the_exact_flow"),
        ),
    ],
    "src/frachybrid/hybrid/loop.py": [
        ("is solved exactly", (T_ALG_LOOP,)),
    ],
    "src/frachybrid/hybrid/memory.py": [
        ("Exact for integer-order", (T_MEM_INT,)),
        ("and is simulated exactly (an approximation", (T_KEEP_OUST,)),
        (
            "state that holds a constant output with zero input",
            TERM + "a verb (tests/hybrid/test_memory.py::test_every_policy_runs_the_fractional_reset_loop)",
        ),
        ("The reset states restart exactly as under", (T_RR, T_RR_PLANT)),
        ("realised: exactly, or expanded into filters", (T_RR,)),
        ("Reset states restart exactly", (T_RR, T_RR_PLANT)),
        ("(exactly by default)", (T_RESTART_ML,)),
        ("reset states exact", (T_RR,)),
    ],
    "src/frachybrid/hybrid/reset_controllers.py": [
        (
            "response is exact.",
            TERM + "FractionalStateSpace's exact frequency response, named as the alternative",
        ),
        ("that stays exactly at zero after a reset never re-fires", (T_K_R, T_CROSS_HELD)),
        (
            "``signals`` holds ``r, y, u, e, d, n``",
            TERM + "a verb (tests/hybrid/test_simulate.py::test_predicate_reset_and_callable_map)",
        ),
    ],
    "src/frachybrid/hybrid/sampling.py": [
        ("the held output itself exactly", (T_SUPERPOSED,)),
        ("runs the discrete controller one sample and holds the new", (T_HELD,)),
        ("an exact integer-order plant: :func:`compiled_run`", (T_COMPILED, T_COMPILED_PC)),
        ("an exact integer-order plant with a controller that runs in Python", (T_STEPPED,)),
        ("``runner`` holds its state", TERM + "a verb (" + T_COMPILED + ")"),
        ("when the flow is the exact integer-order one", (T_COMPILED,)),
        ("(the memory kept exactly", (T_SUPERPOSED,)),
        ("The exact flow's grid", (T_COMPILED,)),
        ("on an exact integer-order plant, or None", (T_STEPPED,)),
    ],
    "src/frachybrid/hybrid/simulate.py": [
        (
            "``result.diverged`` holds the",
            (T_DIVERGE, "tests/hybrid/test_growth.py::test_the_stop_bound_is_relative_to_the_loops_scale"),
        ),
        ("which are exact", (T_LIN_EXACT,)),
    ],
    "src/frachybrid/hybrid/switching.py": [
        (
            "``signals`` holds the current",
            TERM + "a verb (tests/hybrid/test_simulate.py::test_signal_dependent_switching_with_hysteresis)",
        ),
    ],
    "src/frachybrid/metrics.py": [
        ("equals the overshoot for a response that stays above", (T_MAXDEV,)),
        ("stays there exactly", (T_REACH,)),
        ("(the exact Poincaré map", (T_CYCLE,)),
    ],
    "src/frachybrid/models/controllers.py": [
        ("the result is exactly the integer-order controller", (T_FPI_PI, T_FAMILIES)),
        ("``fpi(kp, ki, 1) == pid(kp, ki)`` exactly", (T_FPI_PI,)),
    ],
    "src/frachybrid/models/quasipoly.py": [
        ("exact zeros dropped", (T_CANON,)),
        ("``c/k`` exactly", ("tests/models/test_transfer.py::test_algebra_identities",)),
        ("This form is exact for every real", (T_EXACT_FRAC,)),
        ("round-trip exact coefficients", (T_ROUND_TRIP,)),
    ],
    "src/frachybrid/models/statespace.py": [
        ("so the transfer function is exactly", (T_REALIZE,)),
    ],
    "src/frachybrid/models/transfer.py": [
        ("Exact python-control ``TransferFunction``", (T_TO_CONTROL,)),
    ],
    "src/frachybrid/plotting/text.py": [
        (
            "every label shows exactly what was typed",
            ("tests/plotting/test_text.py::test_simulation_and_bode_plots_draw_any_label",),
        ),
    ],
    "src/frachybrid/plotting/sweep.py": [
        ("each boolean column holds", TERM + "a verb (" + T_PROB + ")"),
    ],
    "src/frachybrid/report/examples/common.py": [
        ("the printed values, exact helpers", TERM + "a name (" + T_FORCED + ")"),
        ("and phase margin ``pm`` exactly", (T_FORCED,)),
    ],
    "src/frachybrid/report/examples/microactuator.py": [
        ("The PCI's limit cycle by the exact Poincaré map", (T_POINCARE_PZT,)),
    ],
    "src/frachybrid/report/examples/servo.py": [
        ("an exact two-spec retuning needs K_p < 0", (T_BOUNDARY,)),
        ("the exact FPI meeting both servo specs", (T_BOUNDARY,)),
    ],
    "src/frachybrid/reset/analysis.py": [
        ("Which exact closed-form CI^α describing function", (T_DF_MARGINS,)),
    ],
    "src/frachybrid/hybrid/diffusive.py": [
        (
            "becomes integer-order in the modes and flows exactly",
            ("tests/hybrid/test_diffusive.py::test_no_reset_loop_against_mittag_leffler_on_0_100",),
        ),
    ],
    "src/frachybrid/discrete/diffusive.py": [
        (
            "Each mode is sampled **exactly for an input linear between",
            (
                "tests/discrete/test_diffusive.py::test_each_mode_is_the_exact_first_order_hold_step",
                "tests/discrete/test_diffusive.py::test_a_ramp_is_integrated_to_the_quadrature_error",
            ),
        ),
    ],
    "src/frachybrid/reset/diffusive_hosidf.py": [
        (
            "exactly in its modes",
            ("tests/reset/test_diffusive_hosidf.py::test_every_rule_is_the_simulated_steady_state",),
        ),
        (
            "from the periodic steady state solved exactly in the diffusive modes",
            ("tests/reset/test_diffusive_hosidf.py::test_every_rule_is_the_simulated_steady_state",),
        ),
        (
            ":func:`~frachybrid.reset.describing.periodic_restart_hosidf`; under ``dc-jump`` it equals",
            (
                "tests/reset/test_diffusive_hosidf.py::test_erase_and_dc_jump_are_the_restart_and_keep_closed_forms",
                "tests/reset/test_diffusive_hosidf.py::test_erase_with_a_shaping_filter_is_the_restart_half_period_solve",
            ),
        ),
        (
            "equals",
            (
                "tests/reset/test_diffusive_hosidf.py::test_erase_and_dc_jump_are_the_restart_and_keep_closed_forms",
            ),
        ),
    ],
    "src/frachybrid/report/examples/memory.py": [
        ("under each rule, exactly in the modes", ("tests/report/test_rows.py::test_memory_hosidf_row",)),
        (
            "(the exact Poincaré cycle at",
            ("tests/hybrid/test_diffusive.py::test_poincare_limit_cycle_of_a_fractional_loop_in_its_modes",),
        ),
    ],
    "src/frachybrid/reset/closedloop.py": [
        ("builds exactly this", (CL + "test_a_unity_lure_loop_is_the_loop",)),
        (
            "(its exact frequency response)",
            ("tests/hybrid/test_shaping.py::test_pseudo_sensitivity_with_shaping_against_the_simulator",),
        ),
        (
            "is found exactly in the frequency domain",
            (
                CL + "test_agrees_with_the_simulator_where_two_resets_hold",
                CL + "test_more_harmonics_converge",
            ),
        ),
        ("the exact jump response", (CL + "test_agrees_with_the_simulator_where_two_resets_hold",)),
        ("Everything but the harmonic sums is exact", (CL + "test_more_harmonics_converge",)),
        (
            "(2 where the assumption holds)",
            (CL + "test_flags_where_the_assumption_fails_and_shows_the_disagreement",),
        ),
        (
            "Where the two-resets-per-period assumption holds",
            (CL + "test_flags_where_the_assumption_fails_and_shows_the_disagreement",),
        ),
    ],
    "src/frachybrid/reset/describing.py": [
        (
            "rule exactly in the diffusive modes",
            (
                "tests/reset/test_diffusive_hosidf.py::test_hosidf_and_the_df_route_a_diffusive_memory_to_the_periodic_solve",
            ),
        ),
        (
            'under ``memory="keep"``, exactly, in the frequency domain',
            (
                EL + "test_keep_steady_state_in_the_frequency_domain_is_the_closed_form",
                EL + "test_coupled_fractional_element_under_keep_against_the_simulator",
            ),
        ),
        (
            "is exact by itself (no truncated sum enters it)",
            (EL + "test_keep_steady_state_in_the_frequency_domain_is_the_closed_form",),
        ),
        (
            "equation with the exact jump response",
            (EL + "test_coupled_fractional_element_under_keep_against_the_simulator",),
        ),
        (
            'under ``"keep"`` exactly in the frequency domain',
            (EL + "test_coupled_fractional_element_under_keep_against_the_simulator",),
        ),
        ("so even harmonics are exactly 0", (EL + "test_hosidf_shapes_even_harmonics_and_errors",)),
        (
            "each one exact solve of",
            (EL + "test_periodic_restart_matches_the_cialpha_closed_form",),
        ),
        ("this is the exact describing function of the CI^α under memory restart", (T_CIA_QUAD,)),
        ("where it equals ``∓ω^{-α} sin φ``", (T_KEEP_DF, T_KEEP_DF_SIM)),
        ("Its first harmonic is exactly", (T_KEEP_DF, T_KEEP_DF_SIM)),
        ("is exactly the keep-memory DF above", (T_KEEP_DF,)),
        ("their frequency response is exact", (T_PICI_SUM,)),
        ("Exact describing function (harmonic ``k``)", (T_CIA_QUAD, T_KEEP_H)),
        ("the exact CI^α DF under memory keep", (T_KEEP_DF, T_KEEP_DF_SIM)),
    ],
    "src/frachybrid/reset/limitcycle.py": [
        (
            "A fractional loop is analysed exactly in its diffusive modes",
            ("tests/hybrid/test_diffusive.py::test_poincare_limit_cycle_of_a_fractional_loop_in_its_modes",),
        ),
        ("the exact reset-to-reset (Poincaré) map", (T_POINCARE, T_POINCARE_PZT)),
        ("The loop flows exactly", (T_POINCARE,)),
        ("The exact flow and reset of an integer-order reset loop", (T_POINCARE, T_POINCARE_CLEGG_EXACT)),
        ("exact: a first-order hold with equal ends is constant", (T_POINCARE_CLEGG_EXACT,)),
    ],
    "src/frachybrid/scenario/run.py": [
        ("found by the exact Poincaré map", (T_ANALYZE_POINCARE,)),
    ],
    "src/frachybrid/scenario/study.py": [
        ("The exact reset-to-reset map's periodic orbit", (T_ANALYZE_POINCARE,)),
        ("The exact Poincaré map's periodic orbit", (T_ANALYZE_POINCARE,)),
        ("by the exact Poincaré map (reset controllers)", (T_ANALYZE_POINCARE, T_STUDY_RESET)),
        ("found by the exact reset-to-reset (Poincaré) map", (T_ANALYZE_POINCARE,)),
        ("the condition holds trivially", (T_STUDY_ONE,)),
        ("The verdict as ``results.json`` holds it", TERM + "a verb (" + T_STUDY_Q + ")"),
    ],
    "src/frachybrid/reset/hbeta.py": [
        ("computed exactly on the frequency grid", (T_HBETA_INTERVAL, T_FEASIBLE)),
        ("meet them form an interval, computed exactly", (T_HBETA_INTERVAL, T_FEASIBLE)),
        ("the same holds on the grid's interval", (T_HBETA_SCAN,)),
    ],
    "src/frachybrid/scenario/schema.py": [
        ("the reset part of ``u`` equals ``gain · r``", (T_GENERAL_JUMP,)),
    ],
    "src/frachybrid/sweeps/core.py": [
        (
            "chunk ``k`` holds cases",
            TERM + "a verb (tests/sweep/test_sweep.py::test_streaming_writes_and_resume)",
        ),
        ("α = 1 is an exact LTI run", (T_LIN_EXACT,)),
        ("the boolean ``column`` holds", TERM + "a verb (" + T_PROB + ")"),
    ],
    "src/frachybrid/timesim/api.py": [
        ('``"exact-lti"`` for the matrix-exponential path', (T_LTI_PC,)),
        ("system with the default method is stepped exactly", (T_LTI_PC, T_TRAP_EXP)),
        ("computed exactly", (T_IMPULSE,)),
        ("sum of powers of ``t`` (exact)", (T_IMPULSE,)),
        ("(exact linear solve per step", (T_ML,)),
        (
            "``x`` holds all",
            TERM + "a verb (tests/timesim/test_solver.py::test_nonlinear_matches_linear_on_a_linear_problem)",
        ),
    ],
    "src/frachybrid/timesim/fft.py": [
        (
            "The real view holds",
            TERM + "a verb (tests/timesim/test_fft.py::test_add_convolutions_matches_numpy)",
        ),
        ("folded in (exactly, when ``n`` is a power of", (T_FOLD,)),
    ],
    "src/frachybrid/timesim/history.py": [
        ("the exact-arithmetic scheme's, rounded once", (T_REFINED,)),
        ("and its exact part is a power", (T_VIRTUAL,)),
        ("This is the same scheme in exact", (T_VIRTUAL,)),
        ("by the exact product integral of the", (T_KEEP_ORDER,)),
        ("the correction is added exactly for the next", (T_KEEP_ORDER,)),
        ("exact correction at lags", (T_KEEP_ORDER,)),
        ("Also holds", TERM + "a verb (" + T_FACTORED + ")"),
        ("exact part of the starting weights' virtual source", (T_VIRTUAL,)),
        ("An exactly singular matrix", (T_TWO_SAMPLES,)),
        ("base rule does not integrate exactly", (T_VIRTUAL, T_ORDER2)),
        ("and the exact part is a power of ``n``", (T_VIRTUAL,)),
        ("the same correction in exact arithmetic", (T_VIRTUAL,)),
        ("exact exponents (orders, q), exact", TERM + "names the returned arrays (" + T_VIRTUAL + ")"),
        ("and the exact part of state ``i`` is", (T_VIRTUAL,)),
        ("and the exact integrals", (T_VIRTUAL,)),
    ],
    "src/frachybrid/timesim/kernels.py": [
        ("The time grid of an exact LTI flow", (T_COMPILED,)),
        ("A sampled-data loop of an exact integer-order flow", (T_COMPILED, T_COMPILED_PC)),
    ],
    "src/frachybrid/timesim/lti.py": [
        ("Exact integer-order LTI flow with first-order hold", (T_TRAP_EXP, T_LTI_PC)),
        ("(exact for ``w`` linear on the step)", (T_TRAP_EXP,)),
        ("The exact first-order-hold step", (T_TRAP_EXP,)),
        ("Exact state ``τ`` seconds into a step", (T_LTI_INSTANTS,)),
        (
            "The exact first-order-hold flow of one step at the dyadic points",
            ("tests/timesim/test_dyadic.py::test_dyadic_states_are_the_exact_flow",),
        ),
    ],
    "src/frachybrid/timesim/methods.py": [
        ("integrate ``t^γ`` exactly for every", (T_ORDER2, T_CONV)),
    ],
    "src/frachybrid/timesim/solver.py": [
        ("Integer-order LTI systems are stepped exactly", (T_LTI_PC,)),
        ("Exact integer-order LTI steps", (T_LTI_PC, T_TRAP_EXP)),
    ],
    "src/frachybrid/timesim/startup.py": [
        ("the exact-arithmetic solution of the block rounded once", (T_REFINED,)),
        ("converted exactly, so the corrected rule is exact", (T_REFINED,)),
        ("``f0`` are taken as exact", (T_REFINED,)),
    ],
    "src/frachybrid/timesim/weights.py": [
        ("within 0.66 ulp of the exact power", (T_POWERS,)),
        ("starting weights that integrate them exactly restore order 2", (T_ORDER2, T_CONV)),
        ("equals the base rule's quadrature error", (T_FACTORED,)),
        ("already integrates exactly", (T_FACTORED,)),
        ("so the corrected rule stays exact for them", (T_ORDER2,)),
        ("``R`` holds the base rule's quadrature errors", TERM + "a verb (" + T_FACTORED + ")"),
        ("exactly (``exponents``; ``rows``", (T_FACTORED,)),
    ],
    "README.md": [
        (
            "solved exactly in the modes)",
            ("tests/reset/test_diffusive_hosidf.py::test_every_rule_is_the_simulated_steady_state",),
        ),
        (
            "plants and linear parts may be fractional; their responses are exact",
            (CL + "test_agrees_with_the_simulator_where_two_resets_hold",),
        ),
        ("exact λ = 0.71 solution is K_p 0.138", (T_FORCED,)),
        ("match (exact Poincaré map)", (T_MAXDEV, T_POINCARE_PZT)),
        ("exact two-spec FPI retuning per α", (T_BOUNDARY,)),
        ("its reciprocal is *exactly* the DF", (T_KEEP_DF, T_KEEP_DF_SIM)),
        ("(exact, no approximation)", (T_README, T_FPI_MARGINS)),
        ("worst gain/phase error against the exact K(jω)", TERM + "names the reference (" + T_README + ")"),
        (
            "## What is exact and what is approximate",
            TERM + "a heading (the section's items are listed below)",
        ),
        ("Frequency responses of fractional transfer functions are evaluated exactly", (T_EXACT_FRAC,)),
        ("Each implicit step of a linear system is an exact linear solve", (T_ML,)),
        ("it equals the exact-arithmetic block rounded once", (T_REFINED,)),
        ("with the default method are stepped exactly", (T_LTI_PC, T_TRAP_EXP)),
        ("exactly in frequency (no Oustaloup filter)", (T_EXACT_FRAC, T_Q_LIMITS)),
        ("fractional memory kept exactly", (T_KEEP_ORDER, T_README)),
        ("located by bisection on the exact flow", (T_INT_RESET,)),
        ("exact first-order-hold matrix exponential for integer-order", (T_LIN_EXACT,)),
        ("(exact CI^α under memory restart *and* keep", (T_CIA_QUAD, T_KEEP_DF)),
        ("(exact reset-to-reset map with Floquet multipliers)", (T_POINCARE,)),
        ("read as a reciprocal, is exactly the describing function", (T_KEEP_DF,)),
        ("exact evaluation on `jω`", (T_EXACT_FRAC,)),
        ("the exact first-order-hold step, written once", (T_TRAP_EXP,)),
        ("exact LTI path", (T_LTI_PC,)),
        ("(exact CI^α, HOSIDF, numerical)", (T_CIA_QUAD, T_DF_SIM)),
        ("exact zeros dropped", (T_CANON,)),
        ("With one subsystem there is no pair: the condition holds", (T_Q_ONE, T_TUNE_ONE)),
    ],
}
