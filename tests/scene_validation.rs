//! Bad input gets a clear error (file, field, reason) and exit status 2; good scenes validate.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A folder of this test process under the system's temporary one, `tag` naming it.
fn scratch_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("squama-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn squama(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_squama"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run squama")
}

/// (file in tests/bad_scenes, field named in the message, fragment of the reason).
const BAD: &[(&str, &str, &str)] = &[
    ("syntax_error", "", "invalid basic string"),
    (
        "unknown_key",
        "indenter.speed_mm_s",
        "unknown field `speed_mm_s`",
    ),
    ("unknown_table", "sauce", "unknown field `sauce`"),
    ("missing_name", "name", "missing field `name`"),
    (
        "missing_radius",
        "indenter.radius_mm",
        "missing field `radius_mm`",
    ),
    (
        "missing_spacing",
        "scales.spacing_mm",
        "missing field `spacing_mm`",
    ),
    (
        "wrong_type",
        "indenter.radius_mm",
        "invalid type: string \"25\", expected a number",
    ),
    (
        "nan_length",
        "substrate.length_mm",
        "must be a finite number",
    ),
    ("negative_radius", "indenter.radius_mm", "must be positive"),
    ("zero_modulus", "material.e_mpa", "must be positive"),
    ("n_above_one", "material.n", "must lie in [0.2, 1]"),
    (
        "angle_90",
        "scales.angle_deg",
        "must lie in (0, 90) degrees",
    ),
    (
        "angle_negative",
        "scales.angle_deg",
        "must lie in (0, 90) degrees",
    ),
    (
        "interpenetrating",
        "scales.spacing_mm",
        "scales interpenetrate at rest",
    ),
    (
        "too_many_scales",
        "scales.count",
        "do not fit on the substrate",
    ),
    ("zero_count", "scales.count", "must be at least 1"),
    (
        "substrate_too_short",
        "scales.count",
        "do not fit on the substrate",
    ),
    (
        "embedded_too_deep",
        "scales.embedded_length_mm",
        "below the substrate depth",
    ),
    (
        "indent_too_deep",
        "indenter.depth_mm",
        "less than the substrate depth",
    ),
    (
        "unknown_preset",
        "material.preset",
        "valid presets: dragon_skin_10, dragon_skin_20, dragon_skin_30",
    ),
    (
        "rate_outside_table",
        "material.test_rate_mm_s",
        "outside Table 6",
    ),
    (
        "rate_without_table",
        "material.test_rate_mm_s",
        "has no rate table",
    ),
    ("preset_and_constants", "material.preset", "not both"),
    ("incomplete_constants", "material", "missing: c_d, n"),
    (
        "unknown_variant",
        "model.foundation",
        "unknown variant `plastic`",
    ),
    ("negative_friction", "scales.friction", ">= 0"),
    (
        "face_ends_on_winkler",
        "solver.face_ends",
        "needs model.foundation = \"shear_layer\"",
    ),
    (
        "indenter_off_substrate",
        "indenter.x_mm",
        "axis must lie over the substrate",
    ),
    ("bad_name", "name", "names the output folder"),
    ("unsafe_dt_safety", "solver.dt_safety", "at most 1"),
    (
        "snap_damping_below_base",
        "solver.snap_damping_ratio",
        ">= solver.damping_ratio",
    ),
    (
        "infinite_spacing",
        "scales.spacing_mm",
        "must be a finite number",
    ),
    // Values a run could not hold or finish (exhausted memory, hung, or overflowed).
    (
        "too_many_samples",
        "solver.samples",
        "must lie in [100, 100000]",
    ),
    (
        "too_few_samples",
        "solver.samples",
        "must lie in [100, 100000]",
    ),
    (
        "tiny_node_spacing",
        "solver.node_spacing_mm",
        "nodes over the substrate",
    ),
    (
        "tiny_fixed_step",
        "solver.dt_s",
        "more than solver.max_steps",
    ),
    ("huge_radius", "indenter.radius_mm", "must be at most 1e5"),
    ("too_shallow", "indenter.depth_mm", "the drive's resolution"),
    (
        "huge_reference_radius",
        "material.reference_radius_mm",
        "must be at most 1e3",
    ),
    ("huge_modulus", "material.e_mpa", "a soft elastomer's range"),
    ("long_name", "name", "must be 1-100 letters"),
    (
        "stiff_shear_layer",
        "model.foundation",
        "dish reaches past the block's ends",
    ),
];

#[test]
fn every_bad_scene_is_refused_with_file_field_and_reason() {
    assert!(BAD.len() >= 15);
    for (case, field, reason) in BAD {
        let file = format!("tests/bad_scenes/{case}.toml");
        assert!(Path::new(env!("CARGO_MANIFEST_DIR")).join(&file).exists());
        for cmd in [
            &["validate", file.as_str()][..],
            &["model", file.as_str()][..],
        ] {
            let out = squama(cmd);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{case} {cmd:?}: {err}");
            assert!(out.stdout.is_empty(), "{case}: nothing on stdout");
            assert!(err.contains(&file), "{case}: names the file: {err}");
            if !field.is_empty() {
                assert!(
                    err.contains(&format!("field `{field}`")),
                    "{case}: field: {err}"
                );
            }
            assert!(err.contains(reason), "{case}: reason `{reason}`: {err}");
        }
    }
}

#[test]
fn corpus_is_covered_by_the_table() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenes");
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().path();
        let stem = name.file_stem().unwrap().to_str().unwrap().to_string();
        assert!(BAD.iter().any(|b| b.0 == stem), "{stem} has no expectation");
    }
}

#[test]
fn syntax_errors_give_line_and_column() {
    let out = squama(&["validate", "tests/bad_scenes/syntax_error.toml"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("syntax_error.toml:1:"), "{err}");
    let out = squama(&["validate", "tests/bad_scenes/wrong_type.toml"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("wrong_type.toml:7:13"), "{err}");
}

#[test]
fn all_errors_of_a_scene_are_reported_together() {
    let out = squama(&["validate", "tests/bad_scenes/embedded_too_deep.toml"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("scales.embedded_length_mm") && err.contains("indenter.depth_mm"));
}

#[test]
fn missing_file_is_a_clear_error() {
    let out = squama(&["validate", "scenes/no-such-scene.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("scenes/no-such-scene.toml") && err.contains("cannot read"));
}

fn shipped_scenes() -> Vec<String> {
    let root = env!("CARGO_MANIFEST_DIR");
    tomls(&Path::new(root).join("scenes"))
        .iter()
        .map(|p| {
            p.trim_start_matches(root)
                .trim_start_matches('/')
                .to_string()
        })
        .collect()
}

#[test]
fn shipped_scenes_validate_and_include_the_thesis_set() {
    let scenes = shipped_scenes();
    for k in 1..=9 {
        assert!(scenes.contains(&format!("scenes/config-{k}.toml")));
    }
    for k in [1, 3] {
        for r in ["2.5", "37.5", "50"] {
            assert!(scenes.contains(&format!("scenes/config-{k}-r{r}.toml")));
        }
        for rate in ["0.5", "2", "5", "10"] {
            assert!(scenes.contains(&format!("scenes/config-{k}-rate{rate}.toml")));
        }
    }
    validates(&scenes);
}

/// `squama validate` accepts every one of the scenes.
fn validates(scenes: &[String]) {
    let mut args = vec!["validate"];
    args.extend(scenes.iter().map(|s| s.as_str()));
    let out = squama(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The scene files in one folder (not its subfolders), sorted.
fn tomls(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.to_str().unwrap().to_string())
        .collect();
    v.sort();
    v
}

/// The 40 geometries of "Geometries not in the repository" stay in the ranges the README
/// states for them; they, the one-value limits and the far set are valid scenes.
#[test]
fn unseen_scenes_validate_and_stay_in_their_stated_ranges() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/unseen");
    let mut scenes = tomls(&dir);
    assert_eq!(scenes.len(), 40);
    for scene in &scenes {
        let s = squama::scene::Scene::load(Path::new(scene))
            .unwrap()
            .scales
            .unwrap();
        let (ls, delta, theta) = (s.exposed_length_mm, s.spacing_mm, s.angle_deg);
        assert!((18.0..=36.0).contains(&ls), "{scene}: l_s {ls}");
        assert!((10.0..=20.0).contains(&delta), "{scene}: delta {delta}");
        assert!((7.0..=15.0).contains(&theta), "{scene}: theta {theta}");
        assert!(ls / delta > 1.0, "{scene}: eta");
    }
    for sub in ["limits", "far"] {
        let n = scenes.len();
        scenes.extend(tomls(&dir.join(sub)));
        assert!(scenes.len() > n, "scenes/unseen/{sub} is empty");
    }
    validates(&scenes);
}

/// Eq. 36 written out again from the thesis, independently of src/closed_form.rs.
fn eq36(
    (e, c_d, n): (f64, f64, f64),
    (ls, le, delta, theta_deg): (f64, f64, f64, f64),
    d: f64,
) -> f64 {
    let (h, t) = (25.0, 1.0);
    let zeta = (n + 1.0) / (2.0 * n);
    let theta = theta_deg * std::f64::consts::PI / 180.0;
    let ls_total = ls + le;
    let lr = ls + le / 2.0;
    let eta = ls / delta;
    let dr1 = 11.0 / 20.0 * (ls_total / ls).powf(0.7) * (delta - t) * theta.sin();
    let r1 = |x: f64| {
        1.5 / lr * e * le * le * h * x.powf(zeta - 1.0) * (le / delta).powf(1.5) * (x / lr).asin()
    };
    if d <= dr1 {
        r1(d)
    } else {
        r1(dr1) + c_d * (0.4 * eta.sqrt()).powf(zeta - 1.0) * (d - dr1).powf(2.0 * zeta - 1.0)
    }
}

#[test]
fn model_command_matches_the_thesis_equations_for_every_shipped_scene() {
    // (E, C_d, n) by preset, (l_s, l_e, delta, theta) by configuration, from Tables 3-6.
    let ds20_rates = [
        ("", 5.813, 0.625),
        ("rate0.5", 6.104, 0.633),
        ("rate2", 6.511, 0.649),
        ("rate5", 6.918, 0.667),
        ("rate10", 7.15, 0.676),
    ];
    for scene in shipped_scenes() {
        let stem = scene
            .trim_start_matches("scenes/")
            .trim_end_matches(".toml");
        let mut parts = stem.splitn(3, '-');
        parts.next();
        let k: u32 = parts.next().unwrap().parse().unwrap();
        let variant = parts.next().unwrap_or("");
        let (e, mut c_d, mut n) = match k {
            6 => (0.15, 2.58, 0.625),
            7 => (0.6, 10.33, 0.625),
            _ => (0.34, 5.813, 0.625),
        };
        if let Some(r) = ds20_rates
            .iter()
            .find(|r| r.0 == variant && !r.0.is_empty())
        {
            c_d = r.1;
            n = r.2;
        }
        let geom = match k {
            1 => None,
            2 => Some((24.0, 11.0, 20.0, 10.0)),
            4 => Some((24.0, 11.0, 10.0, 10.0)),
            5 => Some((24.0, 11.0, 15.0, 5.0)),
            8 => Some((18.0, 11.0, 15.0, 10.0)),
            9 => Some((36.0, 11.0, 15.0, 10.0)),
            _ => Some((24.0, 11.0, 15.0, 10.0)),
        };
        let out = squama(&["model", &scene, "--points", "301"]);
        assert!(out.status.success());
        let csv = String::from_utf8(out.stdout).unwrap();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some("d_mm,force_n,regime"));
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 301);
        assert_eq!(rows[0][0], 0.0);
        assert!((rows[300][0] - 15.0).abs() < 1e-12);
        for r in &rows {
            let d = r[0];
            let want = match geom {
                None => c_d * d.powf((n + 1.0) / (2.0 * n)),
                Some(g) => eq36((e, c_d, n), g, d),
            };
            // The same equations evaluated in another order, printed to round-trip precision.
            let tol = 1e-9 * want.abs().max(1e-9);
            assert!(
                (r[1] - want).abs() <= tol,
                "{scene} d={d}: {} vs {want}",
                r[1]
            );
            let regime = r[2] as u8;
            match geom {
                None => assert_eq!(regime, 0),
                Some(_) => assert!(regime == 1 || regime == 2),
            }
        }
    }
}

#[test]
fn reference_values_of_the_issue() {
    // Computed independently from the thesis (issue text): configuration 3 and 1.
    let f = |scene: &str, d: f64| {
        let out = squama(&["model", scene, "--points", "31"]);
        let csv = String::from_utf8(out.stdout).unwrap();
        csv.lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|x| x.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .find(|r| (r[0] - d).abs() < 1e-9)
            .unwrap()[1]
    };
    assert!((f("scenes/config-3.toml", 5.0) - 33.66).abs() < 0.01);
    assert!((f("scenes/config-3.toml", 10.0) - 141.19).abs() < 0.01);
    assert!((f("scenes/config-1.toml", 10.0) - 115.98).abs() < 0.01);
}

#[cfg(not(feature = "rerun"))]
#[test]
fn asking_for_a_recording_without_the_feature_says_how_to_build_it() {
    let out = squama(&[
        "run",
        "scenes/config-1.toml",
        "--out",
        "/nonexistent/never-written",
        "--rerun",
        "x.rrd",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--features rerun"), "{err}");
}

#[test]
fn check_exits_1_when_a_result_breaks_its_declared_tolerance() {
    let dir = scratch_dir("check");
    let base =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/config-1.toml"))
            .unwrap();
    // The unscaled run is within about 0.5% of eq. 13: 0.1% must fail, 2% must hold.
    for (limit, code) in [("0.001", 1), ("0.02", 0)] {
        let scene = dir.join(format!("tol-{limit}.toml"));
        std::fs::write(&scene, format!("{base}\n[check]\nmax_nrmse = {limit}\n")).unwrap();
        let csv = dir.join("check.csv");
        let out = squama(&[
            "check",
            scene.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(code), "limit {limit}");
        let table = String::from_utf8_lossy(&out.stdout);
        assert_eq!(table.contains("nrmse 0.00"), code == 1, "{table}");
        assert!(csv.exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_refuses_bad_flags_before_running_and_names_them() {
    let dir = scratch_dir("flags");
    let base =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/config-3.toml"))
            .unwrap();
    // A valid scene; only `--anchor refined` makes it invalid (the ratio is the literal's).
    let scene = dir.join("lat.toml");
    let text = format!("{base}\n[model]\nanchor = \"literal\"\nanchor_lateral_ratio = 0.5\n");
    std::fs::write(&scene, text).unwrap();
    let csv = dir.join("c.csv");
    let csv = csv.to_str().unwrap();
    let cases: [(&[&str], &str); 3] = [
        (
            &["--friction", "-1", "--csv", csv],
            "--friction -1: must be",
        ),
        (&["--csv", dir.to_str().unwrap()], "is a folder"),
        (
            &["--anchor", "refined", "--csv", csv],
            "changed by --anchor refined",
        ),
    ];
    for (flags, message) in cases {
        let mut args = vec!["check", scene.to_str().unwrap()];
        args.extend_from_slice(flags);
        let out = squama(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(message), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: nothing ran");
        assert!(!Path::new(csv).exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_whose_step_is_too_short_to_finish_stops_naming_the_settings() {
    let dir = scratch_dir("steps");
    let base =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/config-3.toml"))
            .unwrap();
    // Scales a million million times lighter: a stable step about 1e-6 of the default's.
    let scene = dir.join("light.toml");
    std::fs::write(&scene, format!("{base}\n[solver]\nmass_scale = 1e-12\n")).unwrap();
    let out_dir = dir.join("out");
    let out = squama(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("solver.max_steps") && err.contains("solver.mass_scale"),
        "{err}"
    );
    assert!(!out_dir.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_with_nothing_to_run_and_run_into_a_file_are_refused() {
    let dir = scratch_dir("empty");
    let out = Command::new(env!("CARGO_BIN_EXE_squama"))
        .arg("check")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no scene files"));
    // Refused before the run: the file is left as it was and no result line is printed.
    let file = dir.join("a-file");
    std::fs::write(&file, "keep").unwrap();
    let out = squama(&[
        "run",
        "scenes/config-3.toml",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("is a file"), "{err}");
    assert!(out.stdout.is_empty(), "no result line");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
    // A folder nothing can be written into (Linux's /proc takes no new file, even as root),
    // for a run's outputs and for check's table: refused before anything runs.
    for args in [
        &["run", "scenes/config-3.toml", "--out", "/proc/squama-out"][..],
        &[
            "check",
            "scenes/config-1.toml",
            "--csv",
            "/proc/squama/c.csv",
        ][..],
    ] {
        let out = squama(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("cannot write into /proc") && err.contains("nothing run"),
            "{args:?}: {err}"
        );
        assert!(out.stdout.is_empty(), "{args:?}: nothing ran");
    }
    let out = squama(&[
        "converge",
        "scenes/config-1.toml",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("is a file") && err.contains("nothing run"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn runs_the_rows_closed_form_cannot_describe_complete_with_a_warning() {
    let dir = scratch_dir("warn");
    let row = "[material]\npreset = \"dragon_skin_20\"\n[scales]\nexposed_length_mm = 24.0\n\
               spacing_mm = 15.0\nangle_deg = 10.0\n";
    let cases = [
        // Three scales at the middle, the cylinder's axis 2 mm from the left end.
        (
            "beside",
            "count = 3\n[indenter]\nradius_mm = 25.0\ndepth_mm = 2.0\nx_mm = 2.0\n",
            "touched no scale",
        ),
        (
            "alone",
            "count = 1\n[indenter]\nradius_mm = 25.0\ndepth_mm = 1.0\n",
            "single scale",
        ),
        // A 50 mm node grid under a 25 mm cylinder 1 mm deep (a 14 mm chord).
        (
            "coarse",
            "[indenter]\nradius_mm = 25.0\ndepth_mm = 1.0\n[solver]\nnode_spacing_mm = 50.0\n",
            "too few to resolve it",
        ),
        // A 5 mm block pushed 4.9 mm: the scale the cylinder presses lies under it, by
        // about its 1 mm thickness, so through the block's depth.
        (
            "thin",
            "[indenter]\nradius_mm = 25.0\ndepth_mm = 4.9\n[substrate]\ndepth_mm = 5.0\n",
            "the bed has no floor",
        ),
        // Five times the default drive speed: 2.3% at the ramp's end, short of the stop's 5%
        // held over 0.15 mm.
        (
            "fast",
            "[indenter]\nradius_mm = 25.0\ndepth_mm = 4.0\n[solver]\ndrive_speed_mm_s = 50.0\n",
            "over the 1% of a quasi-static answer",
        ),
        // eta 1.6, but at 80 deg a tip reaches 4.7 mm along the row and the neighbour's face
        // leaves the surface at 14.5 mm.
        (
            "steep",
            "[indenter]\nradius_mm = 25.0\ndepth_mm = 1.0\n",
            "tips do not lie over their neighbours",
        ),
    ];
    // Those the scene alone gives, which `validate` prints too.
    let of_scene = ["alone", "coarse", "steep"];
    for (name, rest, warning) in cases {
        let scene = dir.join(format!("{name}.toml"));
        let text = format!("name = \"{name}\"\n{row}{rest}");
        let text = if name == "steep" {
            text.replace("angle_deg = 10.0", "angle_deg = 80.0")
        } else {
            text
        };
        std::fs::write(&scene, text).unwrap();
        let out_dir = dir.join(name);
        let out = squama(&[
            "run",
            scene.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(0), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(warning), "{name}: {err}");
        // Kept with the outputs, for whoever reads them without the terminal.
        let summary = std::fs::read_to_string(out_dir.join("summary.json")).unwrap();
        let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
        let kept = summary["warnings"].as_array().unwrap();
        assert!(
            kept.iter().any(|w| w.as_str().unwrap().contains(warning)),
            "{name}: {kept:?}"
        );
        let out = squama(&["validate", scene.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(0), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            err.contains(warning),
            of_scene.contains(&name),
            "{name}: {err}"
        );
    }
    // check prints each run's warnings after its table, naming the file.
    let alone = dir.join("alone.toml");
    let out = squama(&[
        "check",
        alone.to_str().unwrap(),
        "--csv",
        dir.join("check.csv").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    let line = format!("{}: warning: a single scale", alone.display());
    assert!(err.contains(&line), "{err}");
    let config3 = squama(&[
        "run",
        "scenes/config-3.toml",
        "--out",
        dir.join("c3").to_str().unwrap(),
    ]);
    assert!(!String::from_utf8_lossy(&config3.stderr).contains("warning"));
    let summary = std::fs::read_to_string(dir.join("c3/summary.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(summary["warnings"], serde_json::json!([]));
    // Its energy balance open by 9.9% of the work (README, "Stress cases").
    let stick = squama(&[
        "run",
        "scenes/stress/stick-slip.toml",
        "--out",
        dir.join("stick").to_str().unwrap(),
    ]);
    assert_eq!(stick.status.code(), Some(0));
    let err = String::from_utf8_lossy(&stick.stderr);
    assert!(err.contains("energy balance closes only"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn calibrate_refuses_scenes_it_would_fit_as_what_they_are_not() {
    // The fit sets the refined anchor's constant on scaled runs: an unscaled scene, or one
    // that runs the literal anchor, is refused before any trial.
    let dir = scratch_dir("calibrate");
    let literal = dir.join("literal.toml");
    let text = std::fs::read_to_string("scenes/config-3.toml").unwrap();
    std::fs::write(&literal, text + "\n[model]\nanchor = \"literal\"\n").unwrap();
    for (scene, why) in [
        ("scenes/config-1.toml", "unscaled"),
        (literal.to_str().unwrap(), "model.anchor = \"literal\""),
    ] {
        let out = squama(&["calibrate", "scenes/config-3.toml", scene]);
        assert_eq!(out.status.code(), Some(2), "{scene}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(scene) && err.contains(why), "{scene}: {err}");
        assert!(out.stdout.is_empty(), "{scene}: no trial");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_names_the_files_of_scenes_that_share_a_name() {
    let dir = scratch_dir("same-name");
    let copy = dir.join("copy.toml");
    let text = std::fs::read_to_string("scenes/config-1.toml").unwrap();
    std::fs::write(&copy, text).unwrap();
    let out = squama(&[
        "check",
        "scenes/config-1.toml",
        copy.to_str().unwrap(),
        "scenes/config-3-r2.5.toml",
        "--csv",
        dir.join("c.csv").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("| config-1 (scenes/config-1.toml) |"),
        "{table}"
    );
    let named = format!("| config-1 ({}) |", copy.display());
    assert!(table.contains(&named), "{table}");
    // A name no other file holds stays as it is.
    assert!(table.contains("| config-3-r2.5 |"), "{table}");
    let _ = std::fs::remove_dir_all(&dir);
}
