//! The hostile corpus's cases: each command and what its one error line must say.

/// One hostile case: the command (`{in}` = the class folder, `{out}` = the output root) and
/// what its one error line must say.
pub(super) struct Case {
    pub(super) class: &'static str,
    pub(super) args: &'static [&'static str],
    pub(super) expect: &'static [&'static str],
}

const fn case(
    class: &'static str,
    args: &'static [&'static str],
    expect: &'static [&'static str],
) -> Case {
    Case {
        class,
        args,
        expect,
    }
}

pub(super) const CASES: &[Case] = &[
    // Panics, once: byte slicing of multi-byte offsets, an unchecked resolution, a seed range's
    // capacity, the standalone battery's missing checks, an observation time of -1e300.
    case(
        "panics",
        &["run", "{in}/offset_multibyte.toml", "--out", "{out}"],
        &[
            "offset_multibyte.toml:5:",
            "time.start_utc",
            "cannot parse time stamp",
        ],
    ),
    case(
        "panics",
        &["run", "{in}/anchor_multibyte.toml", "--out", "{out}"],
        &["anchor_multibyte.toml:32:", "inputs.wind.anchor_utc"],
    ),
    case(
        "panics",
        &["run", "{in}/csv_time_multibyte.toml", "--out", "{out}"],
        &["csv_time_multibyte.csv:3:", "time_utc"],
    ),
    case(
        "panics",
        &["run", "{in}/noisy_resolution_zero.toml", "--out", "{out}"],
        &[
            "noisy_resolution_zero.toml:58:",
            "supervisor[1].forecast.noisy.resolution_s",
        ],
    ),
    case(
        "panics",
        &["sweep", "{in}/sweep_seed_max.toml", "--out", "{out}"],
        &["sweep_seed_max.toml:4:", "axes.seed.to"],
    ),
    case(
        "panics",
        &[
            "plant",
            "battery",
            "{in}/battery_inverted_ramps.toml",
            "{in}/requests.csv",
            "--out",
            "{out}/battery.csv",
        ],
        &["battery_inverted_ramps.toml:7:", "ramp_down_kw_per_s"],
    ),
    case(
        "panics",
        &[
            "decide",
            "../../../../../scenarios/tiny.toml",
            "-s",
            "rule",
            "--observation",
            "{in}/decide_t_huge.json",
        ],
        &["decide_t_huge.json:2:", "field `t_s`", "-1e300"],
    ),
    // Unbounded memory or time, refused before starting.
    case(
        "budget",
        &["sweep", "{in}/sweep_billion_seeds.toml", "--out", "{out}"],
        &["sweep_billion_seeds.toml:3:", "axes.seed", "number of runs"],
    ),
    case(
        "budget",
        &["sweep", "{in}/sweep_billion_grid.toml", "--out", "{out}"],
        &[
            "sweep_billion_grid.toml:4:",
            "axes.param",
            "1000000000 points",
        ],
    ),
    case(
        "budget",
        &["run", "{in}/year_at_10ms.toml", "--out", "{out}"],
        &[
            "year_at_10ms.toml:6:",
            "time.duration_s / time.dt_s",
            "--allow-large",
        ],
    ),
    case(
        "budget",
        &[
            "run",
            "{in}/dispatch_period_below_dt.toml",
            "--out",
            "{out}",
        ],
        &[
            "dispatch_period_below_dt.toml:55:",
            "supervisor[1].dispatch.period_s",
        ],
    ),
    case(
        "budget",
        &["run", "{in}/dispatch_huge_lp.toml", "--out", "{out}"],
        &[
            "dispatch_huge_lp.toml:53:",
            "supervisor[1].dispatch.horizon_s",
            "525600 periods",
        ],
    ),
    case(
        "budget",
        &["run", "{in}/milp_horizon.toml", "--out", "{out}"],
        &[
            "milp_horizon.toml:60:",
            "supervisor[1].fo_switching.milp.horizon_s",
        ],
    ),
    case(
        "budget",
        &["run", "{in}/every_step_wakes.toml", "--out", "{out}"],
        &[
            "every_step_wakes.toml:11:",
            "wind.n_turbines",
            "wind.wake.update",
        ],
    ),
    case(
        "budget",
        &["run", "{in}/dev_zero_table.toml", "--out", "{out}"],
        &["/dev/zero", "not a regular file"],
    ),
    case(
        "budget",
        &["compare", "{in}/figures_memory.toml", "--out", "{out}"],
        &["figures_memory.toml:6:", "memory", "--no-figures"],
    ),
    case(
        "budget",
        &[
            "forecast-study",
            "../../../../../scenarios/tiny.toml",
            "--seeds",
            "100000000",
            "--out",
            "{out}",
        ],
        &["--seeds", "[1, 1000]"],
    ),
    case(
        "budget",
        &[
            "sweep",
            "../../../../../scenarios/sweeps/paper_discharging_fo_grid.toml",
            "--jobs",
            "100000",
            "--out",
            "{out}",
        ],
        &["--jobs"],
    ),
    case(
        "budget",
        &["run", "/dev/zero", "--out", "{out}"],
        &["/dev/zero", "not a regular file"],
    ),
    case(
        "budget",
        &["run", "{in}/faults_many.toml", "--out", "{out}"],
        &["faults_many.toml:50:", "measurement_fault", "at most 1000"],
    ),
    // Garbage that was accepted.
    case(
        "garbage",
        &["run", "{in}/self_discharge_below_dt.toml", "--out", "{out}"],
        &[
            "self_discharge_below_dt.toml:28:",
            "battery.self_discharge_tau_s",
            "explicit Euler",
        ],
    ),
    case(
        "garbage",
        &["run", "{in}/hub_below_radius.toml", "--out", "{out}"],
        &[
            "hub_below_radius.toml:15:",
            "wind.hub_height_m",
            "rotor radius",
        ],
    ),
    case(
        "garbage",
        &["run", "{in}/demand_1e200.toml", "--out", "{out}"],
        &["demand_1e200.toml:43:", "demand.constant.power_kw"],
    ),
    case(
        "garbage",
        &["run", "{in}/capacity_1e300.toml", "--out", "{out}"],
        &["capacity_1e300.toml:18:", "solar.capacity_dc_kw"],
    ),
    case(
        "garbage",
        &["run", "{in}/subnormal_dt.toml", "--out", "{out}"],
        &["subnormal_dt.toml:7:", "time.dt_s", "5e-324"],
    ),
    case(
        "garbage",
        &["run", "{in}/forecast_spread.toml", "--out", "{out}"],
        &[
            "forecast_spread.toml:57:",
            "supervisor[1].forecast.noisy.spread_1h",
        ],
    ),
    case(
        "garbage",
        &["run", "{in}/forecast_correlation.toml", "--out", "{out}"],
        &[
            "forecast_correlation.toml:58:",
            "supervisor[1].forecast.noisy.correlation_time_s",
        ],
    ),
    case(
        "garbage",
        &["run", "{in}/psm3_month_huge.toml", "--out", "{out}"],
        &["psm3_month_huge.csv:5:", "field `Month`", "4294967302"],
    ),
    case(
        "garbage",
        &["run", "{in}/demand_file_scale.toml", "--out", "{out}"],
        &["demand_file_scale.toml:44:", "demand.file.scale"],
    ),
    case(
        "garbage",
        &[
            "plant",
            "wind",
            "{in}/wind_system_hub.toml",
            "../../../plant/cases_example.csv",
            "--out",
            "{out}/wind.csv",
        ],
        &["wind_system_hub.toml:4:", "hub_height_m"],
    ),
    // Names that would have been paths outside --out.
    case(
        "outside",
        &["run", "{in}/name_dotdot.toml", "--out", "{out}"],
        &["name_dotdot.toml:2:", "field `name`", "is not a name"],
    ),
    case(
        "outside",
        &["compare", "{in}/name_absolute.toml", "--out", "{out}"],
        &["name_absolute.toml:2:", "field `name`"],
    ),
    case(
        "outside",
        &["run", "{in}/supervisor_slash.toml", "--out", "{out}"],
        &["supervisor_slash.toml:48:", "supervisor[0].name"],
    ),
    case(
        "outside",
        &["sweep", "{in}/sweep_name.toml", "--out", "{out}"],
        &["sweep_name.toml:1:", "field `name`"],
    ),
    case(
        "outside",
        &["run", "{in}/name_backslash.toml", "--out", "{out}"],
        &["name_backslash.toml:2:", "field `name`"],
    ),
    case(
        "outside",
        &[
            "bless",
            "{in}/name_dot.toml",
            "--baselines",
            "{out}/baselines",
        ],
        &["name_dot.toml:2:", "field `name`"],
    ),
    case(
        "outside",
        &["plot", "{in}/tampered_report"],
        &["report.json:14:", "supervisors[1]", "is not a name"],
    ),
    // Names that split CSV rows and Markdown tables.
    case(
        "outputs",
        &["plot", "{in}/duplicate_report"],
        &["report.json:14:", "supervisors[1]", "listed twice"],
    ),
    case(
        "outputs",
        &["run", "{in}/name_newline.toml", "--out", "{out}"],
        &[
            "name_newline.toml:48:",
            "supervisor[0].name",
            "control character",
        ],
    ),
    case(
        "outputs",
        &["compare", "{in}/name_pipe.toml", "--out", "{out}"],
        &["name_pipe.toml:48:", "supervisor[0].name"],
    ),
    case(
        "outputs",
        &["run", "{in}/name_comma.toml", "--out", "{out}"],
        &["name_comma.toml:48:", "supervisor[0].name"],
    ),
    case(
        "outputs",
        &["run", "{in}/name_unicode.toml", "--out", "{out}"],
        &["name_unicode.toml:48:", "supervisor[0].name"],
    ),
    case(
        "outputs",
        &["run", "{in}/name_quote.toml", "--out", "{out}"],
        &["name_quote.toml:48:", "supervisor[0].name"],
    ),
    // Errors that named the wrong place, or none.
    case(
        "messages",
        &["sweep", "{in}/sweep_axis_value.toml", "--out", "{out}"],
        &[
            "sweep_axis_value.toml:7:",
            "axes.param[0].values",
            "value -5 of `fo.qr`",
        ],
    ),
    case(
        "messages",
        &[
            "sweep",
            "{in}/sweep_axis_combination.toml",
            "--out",
            "{out}",
        ],
        &[
            "sweep_axis_combination.toml:5:",
            "axes.param[0]",
            "dispatch.period_s = 100, dispatch.replan_every_s = 180",
        ],
    ),
    case(
        "messages",
        &["sweep", "{in}/sweep_axis_key.toml", "--out", "{out}"],
        &["sweep_axis_key.toml:6:", "axes.param[0].values", "nosuch"],
    ),
    case(
        "messages",
        &["sweep", "{in}/sweep_supervisor.toml", "--out", "{out}"],
        &["sweep_supervisor.toml:2:", "supervisors[1]", "nope"],
    ),
    case(
        "messages",
        &[
            "decide",
            "../../../../../scenarios/tiny.toml",
            "-s",
            "rule",
            "--observation",
            "{in}/obs_ok.json",
            "--state",
            "{in}/state_wrong_kind.json",
        ],
        &["state_wrong_kind.json:2:", "field `kind`", "`fo`"],
    ),
    case(
        "messages",
        &[
            "decide",
            "../../../../../scenarios/tiny.toml",
            "-s",
            "rule",
            "--observation",
            "{in}/obs_ok.json",
            "--state",
            "{in}/state_untagged.json",
        ],
        &["state_untagged.json", "field `kind`"],
    ),
    case(
        "messages",
        &[
            "decide",
            "../../../../../scenarios/paper_charging.toml",
            "-s",
            "fo",
            "--observation",
            "{in}/obs_ok.json",
            "--state",
            "{in}/state_out_of_range.json",
        ],
        &["state_out_of_range.json:4:", "u_kw[2]"],
    ),
    case(
        "messages",
        &[
            "decide",
            "../../../../../scenarios/tiny.toml",
            "-s",
            "rule",
            "--observation",
            "{in}/observation_soc.json",
        ],
        &["observation_soc.json:4:", "field `soc`"],
    ),
    case(
        "messages",
        &["run", "{in}/name_nul.toml", "--out", "{out}"],
        &[
            "name_nul.toml:48:",
            "supervisor[0].name",
            "control character",
        ],
    ),
    case(
        "messages",
        &["run", "{in}/rule_no_generation.toml", "--out", "{out}"],
        &[
            "rule_no_generation.toml:18:",
            "supervisor[0].rule_based",
            "needs wind or solar",
        ],
    ),
    case(
        "messages",
        &["run", "{in}/name_long.toml", "--out", "{out}"],
        &["name_long.toml:2:", "field `name`", "300 given"],
    ),
];
