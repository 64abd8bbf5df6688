//! The stress suite (issue: error against run time, and stability): every case in
//! `scenes/stress/` either completes with finite outputs and its contacts under the overlap
//! guard, or stops with a message that says what went unstable and which setting to change;
//! and a stopped run leaves earlier outputs as they were. Whether each case meets its own
//! `[check]` expectations is reported by `squama check scenes/stress/*.toml` (README, "Stress
//! cases"); it is asserted here for every case but the ones the README lists as open
//! ([`OPEN`]), so that those that meet theirs keep doing so. Run whole, none scaled down
//! (`row1000`, 1,000 scales, takes about 15 s).

use squama::check::violations;
use squama::model::Model;

/// Cases that do not meet their own `[check]` yet, for the reason the README gives:
/// stick-slip's energy balance, open by 9.9% of the work at the default step, first order in
/// the step, where contacts slide fast and stick again (tests/simulation.rs), with the force
/// converged.
const OPEN: [&str; 1] = ["stick-slip"];
use squama::run::{run, MAX_OVERLAP};
use squama::scene::Scene;

fn stress_scenes() -> Vec<std::path::PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/stress");
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_stress_case_completes_finite_or_stops_naming_a_setting() {
    let scenes = stress_scenes();
    assert!(scenes.len() >= 13, "the suite the issue asks for");
    // Over the cores, the longest (row1000) first.
    let mut order = scenes;
    order.sort_by_key(|p| !p.ends_with("row1000.toml"));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let threads = squama::check::threads();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                match order.get(k) {
                    Some(path) => check_case(path),
                    None => break,
                }
            });
        }
    });
}

fn check_case(path: &std::path::Path) {
    let name = path.file_stem().unwrap().to_string_lossy().to_string();
    let model = Model::compile(&Scene::load(path).expect("parses")).expect("valid");
    let result = run(&model, &mut |_| {});
    if !OPEN.contains(&name.as_str()) {
        let judged = result
            .as_ref()
            .map(|o| (o.clone(), 0.0))
            .map_err(|e| e.0.clone());
        let v = violations(&model, &judged);
        assert!(v.is_empty(), "{name} no longer meets its [check]: {v:?}");
    }
    match result {
        Ok(out) => {
            for r in &out.curve {
                assert!(
                    r.values().iter().all(|v| v.is_finite()),
                    "{name}: non-finite output at d = {}",
                    r.d_mm
                );
            }
            for s in &out.scales {
                assert!(s.rotation_deg.is_finite() && s.anchor_dy_mm.is_finite());
            }
            let s = &out.summary;
            assert!(
                s.nrmse.is_finite() && s.energy_balance_error.is_finite(),
                "{name}"
            );
            // Guards of the run loop rather than physics: a completed run has stopped on no
            // overlap over the limit and stepped exactly to its depth (run.rs); the scenes'
            // own [check] holds their overlaps to far less.
            let t = model.scales.as_ref().map_or(1.0, |r| r.thickness);
            assert!(s.max_penetration_mm <= MAX_OVERLAP * t, "{name}");
            let last = out.curve.last().unwrap();
            assert!(
                (last.d_mm - model.indenter.depth).abs() < 1e-6,
                "{name}: did not reach its depth"
            );
        }
        Err(squama::sim::Unstable(why)) => {
            assert!(
                why.contains("solver."),
                "{name}: the message must name the setting to change: {why}"
            );
        }
    }
}

#[test]
fn a_stopped_run_leaves_earlier_outputs_as_they_were() {
    let dir = std::env::temp_dir().join(format!("squama-stress-{}", std::process::id()));
    let bin = env!("CARGO_BIN_EXE_squama");
    let root = env!("CARGO_MANIFEST_DIR");
    let good = std::process::Command::new(bin)
        .args(["run", &format!("{root}/scenes/config-1.toml"), "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(good.status.success());
    let before: Vec<Vec<u8>> = ["curve.csv", "summary.json"]
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    // A hundred times the drive speed: stops as not quasi-static, status 2.
    let bad = std::process::Command::new(bin)
        .args([
            "run",
            &format!("{root}/scenes/stress/fast100.toml"),
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&bad.stderr);
    assert!(msg.contains("not quasi-static") && msg.contains("solver.drive_speed_mm_s"));
    let after: Vec<Vec<u8>> = ["curve.csv", "summary.json"]
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    assert_eq!(before, after);
    let leftovers = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            let n = e.as_ref().unwrap().file_name();
            n.to_string_lossy().contains("tmp")
        })
        .count();
    assert_eq!(leftovers, 0, "no temporary files left behind");
    std::fs::remove_dir_all(&dir).ok();
}

/// A declared d_r1 tolerance is missed, not skipped, by a scaled run that never reaches d_r1
/// (here the indenter presses the bare substrate beside a row of three scales).
#[test]
fn a_d_r1_tolerance_fails_when_d_r1_is_never_reached() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/config-3.toml");
    let mut scene = Scene::load(&path).expect("parses");
    scene.scales.as_mut().expect("scaled").count = Some(3);
    scene.indenter.x_mm = Some(20.0);
    scene.indenter.depth_mm = 3.0;
    scene.check.max_d_r1_error = Some(0.35);
    let model = Model::compile(&scene).expect("valid");
    let out = run(&model, &mut |_| {}).expect("stable");
    assert_eq!(out.summary.d_r1_mm, None);
    let v = violations(&model, &Ok((out, 0.0)));
    assert!(v.iter().any(|m| m.contains("d_r1 never reached")), "{v:?}");
}
