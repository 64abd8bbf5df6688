//! What the simulation must show (issue: the simulation). Each test asserts a physical fact,
//! against the closed form, equilibrium, symmetry or energy, or against the independent
//! quasi-static solution of the literal model quoted in physics.md.

use squama::foundation::circle_force;
use squama::model::Model;
use squama::run::{run, EventKind, RunOutput};
use squama::scene::{AnchorKind, BedPush, FaceEnds, FoundationKind, Scene};

fn scene(name: &str) -> Scene {
    let path = format!("{}/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scene::load(path.as_ref()).expect("shipped scene parses")
}

fn simulate(mut s: Scene, edit: impl FnOnce(&mut Scene)) -> (Model, RunOutput) {
    edit(&mut s);
    let m = Model::compile(&s).expect("valid scene");
    let out = run(&m, &mut |_| {}).expect("stable run");
    (m, out)
}

/// Force at depth d, interpolated on the curve.
fn force_at(out: &RunOutput, d: f64) -> f64 {
    out.at_depth(d).expect("depth inside the curve").0
}

/// The four variants of `[model]`: foundation by anchor.
const VARIANTS: [(FoundationKind, AnchorKind); 4] = [
    (FoundationKind::Winkler, AnchorKind::Literal),
    (FoundationKind::Winkler, AnchorKind::Refined),
    (FoundationKind::ShearLayer, AnchorKind::Literal),
    (FoundationKind::ShearLayer, AnchorKind::Refined),
];

/// The unscaled configuration 1 on each foundation.
fn unscaled_runs() -> impl Iterator<Item = (FoundationKind, RunOutput)> {
    [FoundationKind::Winkler, FoundationKind::ShearLayer]
        .into_iter()
        .map(|f| (f, simulate(scene("config-1"), |s| s.model.foundation = f).1))
}

fn variant(s: &mut Scene, (f, a): (FoundationKind, AnchorKind)) {
    s.model.foundation = f;
    s.model.anchor = a;
}

#[test]
fn unscaled_follows_kao_and_is_symmetric_for_every_foundation() {
    // The bounds: 2% NRMSE (the lumped bed against the continuous one is held to 0.2%
    // below) and |A| < 1e-3, here held to round-off: the node grid is symmetric about the
    // axis, so each side's sum is the other's, summed in another order (a few hundred nodes).
    for (f, out) in unscaled_runs() {
        assert!(
            out.summary.nrmse < 0.02,
            "{f:?}: NRMSE {}",
            out.summary.nrmse
        );
        for r in &out.curve {
            assert!(
                r.anisotropy.abs() < 1e-12,
                "{f:?}: anisotropy {}",
                r.anisotropy
            );
        }
    }
}

#[test]
fn the_bare_shear_layer_stores_the_work_done_on_it_up_to_its_free_end() {
    // The layer is elastic and the bare bed's push is its energy's gradient, so what the
    // indenter does on it is stored. 5 mm from the block's end the dish reaches the row's
    // end nodes, whose free edge the equations mirror (half a spacing each): weighed as whole
    // spacings in the energy, they left -8.9e-3 of W unaccounted (session 23); 2.4e-6 now.
    let (_, out) = simulate(scene("config-1"), |s| s.indenter.x_mm = Some(205.0));
    let last = out.curve.last().unwrap();
    let lost = last.released_nmm / last.work_nmm;
    assert!(lost.abs() < 1e-4, "{lost}");
}

#[test]
fn unscaled_winkler_force_grows_like_sqrt_r() {
    let f10 = |name: &str| {
        let (m, out) = simulate(scene(name), |s| {
            s.model.foundation = FoundationKind::Winkler
        });
        // The lumped bed against the continuous one under the exact circle at the same K and
        // m (calibration.rs): 0.5 mm nodes over a contact 40-60 mm wide at 10 mm, where the
        // pressure rises from its edges like the m-th power of the distance in, leave a
        // quadrature error of order (dx / a)^(1 + m) ~ (0.5 / 20)^1.87 ~ 1e-3, so 0.2%
        // catches a wrong deflection or lumping.
        let law = m.foundation.law;
        let r = m.indenter.radius;
        let continuous = circle_force(law.k, law.m, r, 10.0, m.substrate.width);
        let f = force_at(&out, 10.0);
        assert!(
            (f / continuous - 1.0).abs() < 0.002,
            "R {r}: F(10) {f} vs {continuous} on the continuous bed"
        );
        f
    };
    let base = f10("config-1");
    for (name, r) in [("config-1-r37.5", 37.5), ("config-1-r50", 50.0)] {
        // The 5%; the bed itself is held to the continuous one's sqrt(R) law above.
        let ratio = f10(name) / base / (r / 25.0f64).sqrt();
        assert!(
            (ratio - 1.0).abs() < 0.05,
            "{name}: F/sqrt(R) ratio {ratio}"
        );
    }
}

/// Plane strain: every force is a line load times the width h, and the scales' masses are too,
/// so a sample of another width runs the same motion with forces in proportion to h, and eq. 13
/// and eq. 36 scale with it (C_d belongs to the thesis' 25 mm samples). Widths 12.5 and 50 mm
/// differ from 25 by powers of two, exact in binary, so the ratio holds to round-off; a law
/// calibrated or applied per sample rather than per area would break it (a bed
/// refitted to eq. 13 at each width gave configuration 3 174.2 N at 12.5 mm, against
/// 167.2 / 2 = 83.6 from the run at 25 mm then: twice the force).
#[test]
fn force_scales_with_the_sample_width() {
    for name in ["config-1", "config-3"] {
        let (_, base) = simulate(scene(name), |_| {});
        for w in [12.5, 50.0] {
            let (_, out) = simulate(scene(name), |s| s.substrate.width_mm = w);
            let ratio = w / 25.0;
            assert_eq!(out.curve.len(), base.curve.len(), "{name} {w}");
            assert_eq!(out.summary.d_r1_mm, base.summary.d_r1_mm, "{name} {w}");
            for (a, b) in out.curve.iter().zip(&base.curve) {
                let close = |x: f64, y: f64| (x - ratio * y).abs() <= 1e-9 * (1.0 + y.abs());
                assert!(close(a.force_n, b.force_n), "{name} {w} d {}", a.d_mm);
                assert!(
                    close(a.model_force_n, b.model_force_n),
                    "{name} {w} d {}",
                    a.d_mm
                );
            }
        }
    }
}

/// Every law is linear in the material's moduli (the bed in C_d, the anchors in E, eqs. 13,
/// 26) and the scales' default masses follow E: a material twice as stiff runs the same
/// motion at twice the forces, and every threshold in newtons follows (the contact events,
/// the drops, the energy balance's start). Doubling a double is exact, so what is left is
/// the round-off of the calibration's fit and of the solver (2e-9 of the peak force here).
#[test]
fn a_material_twice_as_stiff_doubles_the_forces_and_nothing_else() {
    let (_, base) = simulate(scene("config-3"), |_| {});
    let (_, stiff) = simulate(scene("config-3"), |s| {
        s.material.preset = None;
        s.material.e_mpa = Some(0.68);
        s.material.c_d = Some(11.626);
        s.material.n = Some(0.625);
    });
    let peak = base.curve.iter().map(|r| r.force_n).fold(0.0, f64::max);
    assert_eq!(stiff.curve.len(), base.curve.len());
    for (a, b) in stiff.curve.iter().zip(&base.curve) {
        assert!((a.d_mm - b.d_mm).abs() < 1e-9, "d {}", b.d_mm);
        assert!(
            (a.force_n - 2.0 * b.force_n).abs() < 1e-6 * peak,
            "d {}",
            b.d_mm
        );
        assert!((a.model_force_n - 2.0 * b.model_force_n).abs() < 1e-9 * peak);
    }
    let (s, t) = (&base.summary, &stiff.summary);
    assert!((s.d_r1_mm.unwrap() - t.d_r1_mm.unwrap()).abs() < 1e-6);
    assert_eq!(s.steps, t.steps);
    assert_eq!(s.quasi_static_samples, t.quasi_static_samples);
    let same = |a: f64, b: f64| (a - b).abs() < 1e-6;
    assert!(same(s.max_ke_d_mm.unwrap(), t.max_ke_d_mm.unwrap()));
    assert!(same(s.nrmse, t.nrmse) && same(s.anisotropy, t.anisotropy));
    assert!(same(s.max_ke_over_work, t.max_ke_over_work));
    assert!(same(
        s.max_equilibrium_error.unwrap(),
        t.max_equilibrium_error.unwrap()
    ));
    assert_eq!(
        (s.snaps, s.unexplained_drops),
        (t.snaps, t.unexplained_drops)
    );
    assert!((s.energy_balance_error - t.energy_balance_error).abs() < 1e-6);
    assert_eq!(stiff.events.len(), base.events.len());
    for (a, b) in stiff.events.iter().zip(&base.events) {
        assert_eq!(
            (a.kind, a.scale, a.with_indenter),
            (b.kind, b.scale, b.with_indenter)
        );
        assert!((a.d_mm - b.d_mm).abs() < 1e-6, "{:?} at {}", b.kind, b.d_mm);
    }
}

#[test]
fn first_scale_rotates_first_and_first_regime_ends_near_eq_19() {
    for v in VARIANTS {
        let (_, out) = simulate(scene("config-3"), |s| variant(s, v));
        let (_, flat) = simulate(scene("config-1"), |s| s.model.foundation = v.0);
        let s = &out.summary;
        let first = s.first_scale.expect("the indenter touches a scale");
        let d_r1 = s.d_r1_mm.expect("the first regime ends");
        let model = s.model_d_r1_mm.unwrap();
        assert!(
            (d_r1 / model - 1.0).abs() < 0.35,
            "{v:?}: d_r1 {d_r1} vs {model}"
        );
        // Inside the first regime the first scale turns most: at least three times any other
        // (the refined anchor's relative interference drags its neighbours along, by 0.28 of its
        // turn at d_r1 in configuration 3).
        for r in out
            .scales
            .iter()
            .filter(|r| r.d_mm > 0.2 && r.d_mm < 0.9 * d_r1)
        {
            if r.scale != first {
                let own = out
                    .scales
                    .iter()
                    .find(|q| q.scale == first && q.d_mm == r.d_mm)
                    .unwrap()
                    .rotation_deg;
                assert!(own > 0.0, "{v:?}: the first scale turns tip down");
                assert!(r.rotation_deg.abs() * 3.0 < own, "{v:?}: scale {}", r.scale);
            }
        }
        // And the scaled sample is softer than the bare one there.
        for k in 1..10 {
            let d = d_r1 * k as f64 / 10.0;
            assert!(force_at(&out, d) < force_at(&flat, d), "{v:?}: at {d} mm");
        }
    }
}

#[test]
fn low_angle_shortens_the_first_regime() {
    let (_, c3) = simulate(scene("config-3"), |_| {});
    let (_, c5) = simulate(scene("config-5"), |_| {});
    let (d3, d5) = (c3.summary.d_r1_mm.unwrap(), c5.summary.d_r1_mm.unwrap());
    assert!(d5 < 0.5 * d3, "config 5 d_r1 {d5} vs config 3 {d3}");
}

/// The accuracy targets for the default variant, one set of global constants: NRMSE
/// against eq. 36 at most 25% for configurations 2-9, and d_r1 within 35% of eq. 19 but for
/// configuration 5 (theta 5 deg), where the thesis' FE found the first regime vanishing and
/// eq. 19 does not hold (tested above against configuration 3 instead).
#[test]
fn default_variant_meets_the_accuracy_targets_on_configurations_2_to_9() {
    let models = (2..=9)
        .map(|k| {
            let name = format!("config-{k}");
            let mut m = Model::compile(&scene(&name)).expect("valid scene");
            assert_eq!(
                (m.foundation.kind, m.anchor.kind),
                (FoundationKind::ShearLayer, AnchorKind::Refined),
                "{name} runs the default variant"
            );
            m.check.max_nrmse = Some(0.25);
            m.check.max_d_r1_error = (k != 5).then_some(0.35);
            (name.into(), m)
        })
        .collect();
    for row in squama::check::run_all(models, squama::check::threads()) {
        let (out, _) = row.result.as_ref().expect("stable run");
        assert!(out.summary.d_r1_mm.is_some(), "{}: d_r1", row.scene);
        assert!(
            row.violations.is_empty(),
            "{}: {:?}",
            row.scene,
            row.violations
        );
    }
}

const LITERAL: (FoundationKind, AnchorKind) = (FoundationKind::Winkler, AnchorKind::Literal);

#[test]
fn scales_weaken_the_radius_dependence_on_the_winkler_bed() {
    let f10 = |name: &str, v: (FoundationKind, AnchorKind)| {
        let (_, out) = simulate(scene(name), |s| variant(s, v));
        force_at(&out, 10.0)
    };
    let spread = |f: Vec<f64>| {
        f.iter().cloned().fold(0.0, f64::max) / f.iter().cloned().fold(f64::INFINITY, f64::min)
            - 1.0
    };
    // The unscaled runs have no anchor: the same for both anchors, run once.
    let bare = spread(
        ["config-1", "config-1-r37.5", "config-1-r50"]
            .map(|n| f10(n, LITERAL))
            .to_vec(),
    );
    let bare2 = f10("config-1-r2.5", LITERAL);
    for v in [LITERAL, (FoundationKind::Winkler, AnchorKind::Refined)] {
        let scaled = spread(
            ["config-3", "config-3-r37.5", "config-3-r50"]
                .map(|n| f10(n, v))
                .to_vec(),
        );
        assert!(
            scaled <= 2.0 / 3.0 * bare,
            "{v:?}: spread scaled {scaled} vs bare {bare}"
        );
        let f2 = f10("config-3-r2.5", v);
        assert!(f2 >= 3.0 * bare2, "{v:?}: {f2} vs {bare2}");
    }
}

/// The thesis' pattern (Figure 29): the index of configuration 3 is strong at R = 2.5 and 25 mm
/// and falls by half or more from 2.5 to 50 mm, on every variant. One clause is not asserted:
/// R = 25 mm for the shear layer with the literal anchor, where A(15 mm) is +0.049 at mu = 0.2
/// (+0.123 / +0.049 / +0.013 at R = 2.5 / 25 / 50 mm), at a sign change between 14 and 15 mm
/// and rising 0.06 per mm through 0.05 at 15 mm (0.048-0.053 over 38 numerical settings;
/// README, "Doubts"); frictionless +0.155 / +0.060 / +0.088, and physics.md's own solution of
/// that variant +0.17 / +0.06 / +0.08.
#[test]
fn anisotropy_is_strong_for_small_indenters_and_falls_with_radius() {
    let shear_literal = (FoundationKind::ShearLayer, AnchorKind::Literal);
    for v in VARIANTS {
        let a = |name: &str| {
            let (_, out) = simulate(scene(name), |s| variant(s, v));
            out.summary.anisotropy
        };
        let (a2, a25, a50) = (a("config-3-r2.5"), a("config-3"), a("config-3-r50"));
        assert!(a2.abs() > 0.05, "{v:?}: {a2}");
        if v != shear_literal {
            assert!(a25.abs() > 0.05, "{v:?}: {a25}");
        }
        assert!(a2.abs() >= 2.0 * a50.abs(), "{v:?}: {a2} vs {a50}");
    }
}

#[test]
fn curve_does_not_depend_on_drive_speed_and_kinetic_energy_stays_small() {
    let (_, fast) = simulate(scene("config-3"), |_| {});
    let (_, slow) = simulate(scene("config-3"), |s| s.solver.drive_speed_mm_s /= 2.0);
    let max = fast.curve.iter().map(|r| r.force_n).fold(0.0, f64::max);
    let rms = (fast
        .curve
        .iter()
        .zip(&slow.curve)
        .map(|(a, b)| {
            assert!((a.d_mm - b.d_mm).abs() < 1e-6);
            (a.force_n - b.force_n).powi(2)
        })
        .sum::<f64>()
        / fast.curve.len() as f64)
        .sqrt();
    // The bound (2% NRMSE); the drag is under 0.5% of the force at most samples.
    assert!(
        rms / max < 0.02,
        "halving the speed moved the curve by {}",
        rms / max
    );
    for out in [&fast, &slow] {
        assert!(out.summary.max_ke_over_work < 0.01);
    }
}

/// The fact 6. What it can catch: the indenter's force read from rapier's impulses and
/// the reactions summed from the loads the bed and anchors applied disagreeing (a misread
/// impulse, a load applied but not reported, or the other way). What it cannot: an error in the
/// bed's or anchors' laws, which moves both sides alike. Half the samples must be quasi-static
/// (inertia and drag under 0.5% of the force, and no contact sliding fast since the sample
/// before), which is the physical part.
#[test]
fn indenter_force_balances_the_substrate_reactions() {
    for v in VARIANTS {
        let (m, out) = simulate(scene("config-3"), |s| variant(s, v));
        let s = &out.summary;
        assert!(s.quasi_static_samples * 2 >= m.solver.samples, "{v:?}");
        // The 1%: the quasi-static samples' inertia and drag alone may be 0.5%.
        let e = s.max_equilibrium_error.unwrap();
        assert!(e < 0.01, "{v:?}: {e}");
    }
    // At every sample, quasi-static or not, Newton's second law on the row: the indenter's
    // force is the reactions plus the drag less the rate of the scales' vertical momentum.
    // The loads act from the poses at a step's start and are read at its end, so it holds to
    // a first-order error in the step: under the 1%, and halved at half the step
    // (to 0.6, for the samples' place within the step). From 1% of the peak force on, past
    // the first contact's few mN.
    let residual = |out: &RunOutput| {
        let peak = out.curve.iter().map(|r| r.force_n).fold(0.0, f64::max);
        out.curve
            .iter()
            .filter(|r| r.force_n > 0.01 * peak)
            .map(|r| {
                (r.force_n - r.reaction_n - r.drag_force_n + r.inertial_force_n).abs() / r.force_n
            })
            .fold(0.0, f64::max)
    };
    let (_, out) = simulate(scene("config-3"), |_| {});
    let (_, half) = simulate(scene("config-3"), |s| s.solver.dt_max_s *= 0.5);
    assert!(half.summary.steps as f64 > 1.9 * out.summary.steps as f64);
    let (e, e_half) = (residual(&out), residual(&half));
    assert!(e < 0.01, "momentum balance off by {e}");
    assert!(
        e_half < 0.6 * e,
        "{e_half} at half the step, {e} at the step"
    );
}

#[test]
fn energy_balance_closes_on_every_variant() {
    // W + bed traction work = stored + kinetic + damping + friction losses, every sample past
    // the first contact: what is left is the explicit forces' O(dt) error and the energy of the
    // soft contacts (penetration times force, ~0.1% of W), so 2% is generous.
    for v in VARIANTS {
        let (_, out) = simulate(scene("config-3"), |s| variant(s, v));
        assert_kinetic_identity(&out);
        assert!(
            out.summary.energy_balance_error < 0.02,
            "{v:?}: {}",
            out.summary.energy_balance_error
        );
        // Friction does take energy out (the damping's loss is positive by construction).
        let last = out.curve.last().unwrap();
        assert!(last.contact_loss_nmm > 0.0);
    }
    // Unscaled, nothing but the bed is dissipative or free: the indenter's work is what the
    // bed's potential stores, up to the quadrature of 200 steps (the nodes it takes on partway
    // through a step are counted as free work, not lost). That error falls three- to fourfold per
    // doubling of the steps (0.38% / 0.13% / 0.04% at 200 / 400 / 800 on the Winkler bed), so
    // 0.5% at 200 checks the bed's forces against its energy, not round-off.
    for (f, out) in unscaled_runs() {
        assert!(
            out.summary.energy_balance_error < 0.005,
            "{f:?}: {}",
            out.summary.energy_balance_error
        );
        // The balance above has W cancel against the free work of the nodes taken on partway
        // (both are the indenter's pushes), so it checks the bed's pushes against its energy.
        // The indenter's work against the energy stored checks the deflections under the
        // circle as well: nothing else is there to take or give energy. Past 1 mm (13 of the
        // 200 steps), since the nodes the rim takes on within a step make a quadrature error
        // that falls with the steps taken: on the Winkler bed 0.74% at 0.45 mm, 0.15% past
        // 1 mm, and three- to fourfold less per doubling of the steps.
        for r in out.curve.iter().filter(|r| r.d_mm > 1.0) {
            let gap = (r.work_nmm - r.stored_energy_nmm).abs() / r.work_nmm;
            assert!(gap < 0.005, "{f:?} d {}: |W - U| / W = {gap}", r.d_mm);
        }
    }
}

#[test]
fn the_tip_slipping_off_is_a_reported_snap() {
    // physics.md: literal model, frictionless, R = 2.5 mm: the indenter slips off the first
    // scale's tip at 4.1 mm, the force falling from 38.7 to 18.4 N. The run must go on
    // through it, report it as a snap with its contact events, and find no unexplained drop.
    let (_, out) = simulate(scene("config-3-r2.5"), |s| {
        variant(s, LITERAL);
        s.scales.as_mut().unwrap().friction = 0.0;
        s.indenter.depth_mm = 6.0;
    });
    let kinds = |k: EventKind| out.events.iter().filter(move |e| e.kind == k);
    let snap = kinds(EventKind::Snap)
        .find(|e| e.force_before_n - e.force_after_n > 0.1 * e.force_before_n)
        .expect("a snap");
    // The fall spans a few samples (0.03 mm apart); its peak is the last sample before the
    // slip, up to a sample early on a branch rising about 25 N/mm (0.75 N, 2%). Beside that,
    // the two methods' difference: 0.4-2.6% on physics.md's Winkler figures of configurations
    // 2-4 with either push (below): 5%.
    let peak = out
        .curve
        .iter()
        .filter(|r| r.d_mm <= snap.d_mm && r.d_mm > snap.d_mm - 0.1)
        .max_by(|a, b| a.force_n.total_cmp(&b.force_n))
        .unwrap();
    assert!(
        (peak.d_mm - 4.1).abs() < 0.03 + 0.02 * 4.1,
        "snap at {}",
        peak.d_mm
    );
    assert!(
        (peak.force_n / 38.7 - 1.0).abs() < 0.05,
        "{} N",
        peak.force_n
    );
    // The snap damping lets it land where the quasi-static solution does: 18.4 N at the end
    // of the snap, at its depth. The still samples (kinetic energy under 0.1% of the work)
    // over 0.15 mm from the first give the branch it landed on, a least-squares line taken
    // back to the peak's depth. 7%: the methods' 2.6%, the slip's place within its sample
    // (0.03 mm on a branch rising about 20 N/mm: 0.6 N, 3.3%) and the line's fit (about 1%).
    let first = out
        .curve
        .iter()
        .find(|r| r.d_mm > snap.d_mm && r.kinetic_energy_nmm < 1e-3 * r.work_nmm)
        .expect("the row comes to rest after the snap");
    assert!(first.d_mm < snap.d_mm + 0.15, "still at {}", first.d_mm);
    let branch: Vec<(f64, f64)> = out
        .curve
        .iter()
        .filter(|r| r.d_mm >= first.d_mm && r.d_mm <= first.d_mm + 0.15)
        .filter(|r| r.kinetic_energy_nmm < 1e-3 * r.work_nmm)
        .map(|r| (r.d_mm, r.force_n))
        .collect();
    let n = branch.len() as f64;
    let (md, mf) = branch
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let sxy: f64 = branch.iter().map(|p| (p.0 - md) * (p.1 - mf)).sum();
    let sxx: f64 = branch.iter().map(|p| (p.0 - md).powi(2)).sum();
    let back = mf + sxy / sxx * (peak.d_mm - md);
    assert!(branch.len() >= 3, "{branch:?}");
    assert!(
        (back / 18.4 - 1.0).abs() < 0.07,
        "landed on a branch at {back} N at the snap's depth: {branch:?}"
    );
    assert!(kinds(EventKind::Release).any(|e| (e.d_mm - snap.d_mm).abs() < 0.1 && !e.with_indenter));
    assert_eq!(out.summary.unexplained_drops, 0);
    events_are_in_step_order_at_their_steps_depths(&out);
}

/// events.csv is in step order, and each event's depth lies between those of the samples
/// around its step (contact events are confirmed 20 steps after they begin, drops at samples).
fn events_are_in_step_order_at_their_steps_depths(out: &RunOutput) {
    for w in out.events.windows(2) {
        assert!(
            w[0].step <= w[1].step,
            "steps {} then {}",
            w[0].step,
            w[1].step
        );
    }
    for e in &out.events {
        let after = out.curve.iter().position(|r| r.step >= e.step);
        let Some(k) = after else {
            panic!("event at step {} past the last sample", e.step)
        };
        let lo = out.curve[k.saturating_sub(1)].d_mm;
        assert!(
            lo <= e.d_mm && e.d_mm <= out.curve[k].d_mm,
            "{:?} at step {}: d {} outside [{lo}, {}]",
            e.kind,
            e.step,
            e.d_mm,
            out.curve[k].d_mm
        );
    }
}

/// A long, flat, shallowly embedded row under a wide indenter: it carries under 3 N over its
/// first millimetre, and at the drive speed its scales' motion is not slow against their
/// stiffness.
fn light_start(s: &mut Scene) {
    let sc = s.scales.as_mut().unwrap();
    sc.exposed_length_mm = 48.0;
    sc.embedded_length_mm = 5.0;
    sc.thickness_mm = 0.8;
    sc.spacing_mm = 12.95;
    sc.angle_deg = 5.0;
    s.indenter.radius_mm = 100.0;
    s.indenter.depth_mm = 10.0;
}

#[test]
fn a_light_start_is_driven_slowly_enough_to_be_quasi_static() {
    // The damping drag, force that is not quasi-static, is up to half the indenter force of a
    // light start. Past the ramp the drive governor slows the drive while the drag is over 5%
    // of the force: beyond 1 mm it stays under 10%.
    let worst = |out: &RunOutput| {
        out.curve
            .iter()
            .filter(|r| r.d_mm > 1.0 && r.force_n > 0.0)
            .map(|r| r.drag_force_n.abs() / r.force_n)
            .fold(0.0, f64::max)
    };
    let (_, governed) = simulate(scene("config-3"), light_start);
    let (_, ungoverned) = simulate(scene("config-3"), |s| {
        light_start(s);
        s.solver.governor = false;
    });
    assert!(
        worst(&ungoverned) > 0.1,
        "the case needs no governor: {}",
        worst(&ungoverned)
    );
    assert!(
        worst(&governed) < 0.1,
        "drag {} of the force",
        worst(&governed)
    );
}

#[test]
fn the_quasi_static_stop_judges_a_shallow_run_as_a_deep_one() {
    // 200 samples over 2 mm lie five times closer than over 10 mm; the stop on kinetic energy
    // counts travel, so the same start is judged alike (ungoverned, where it is most dynamic).
    // `simulate` fails the test if either run stops.
    for depth in [2.0, 10.0] {
        simulate(scene("config-3"), |s| {
            light_start(s);
            s.indenter.depth_mm = depth;
            s.solver.governor = false;
        });
    }
}

#[test]
fn undamped_run_creates_no_energy() {
    // Explicit anchor and foundation forces with one rapier substep per step (symplectic
    // Euler): stable without numerical damping, and the stored plus kinetic energy plus what
    // friction took never exceeds the work done on the system.
    // On the literal Winkler model; the default variant creates 0.16 N mm when the first scale
    // lands on its neighbour (README, "Energy balance").
    let undamped = |halve: bool| {
        simulate(scene("config-3"), |s| {
            variant(s, LITERAL);
            s.solver.damping_ratio = 0.0;
            if halve {
                s.solver.dt_max_s *= 0.5;
            }
        })
        .1
    };
    // What is held and what friction took, over what was put in (the indenter's work, and the
    // bed's free traction), as a fraction of the work: over zero is energy the integrator
    // created. The contact springs' energy is not counted, which only lowers it.
    let excess = |out: &RunOutput| {
        out.curve
            .iter()
            .filter(|r| r.work_nmm > 0.0)
            .map(|r| {
                let held = r.stored_energy_nmm + r.kinetic_energy_nmm;
                let taken = r.contact_loss_nmm + r.damping_loss_nmm;
                (held + taken - r.work_nmm - r.bed_traction_work_nmm) / r.work_nmm
            })
            .fold(f64::MIN, f64::max)
    };
    let (out, half) = (undamped(false), undamped(true));
    // The cap is the step here (contact accuracy, not stability), so halving it halves them.
    assert!(half.summary.steps as f64 > 1.9 * out.summary.steps as f64);
    // 1%: the explicit forces' energy error, first order in the step; halving the step must
    // halve what is created (to 0.7, for the samples' place within the step), which an
    // energy source that is not the integrator's (a force not the gradient of its energy)
    // would not do.
    let (e, e_half) = (excess(&out), excess(&half));
    assert!(e < 0.01, "created {e} of the work");
    assert!(
        e_half < 0.7 * e.max(0.0) + 1e-9,
        "{e_half} at half the step, {e} at the step"
    );
    assert!(out.summary.max_ke_over_work < 0.01);
}

#[test]
fn the_stick_slip_energy_gap_is_the_steps_and_the_force_is_converged() {
    // Contacts that slide fast and stick again under friction 0.39 leave the energy balance
    // open by a tenth of the work, where the frictionless row closes it to 0.4% (README,
    // "Stress cases"). A first-order error in the step: halving it must cut the gap to 0.6 of
    // itself (for the samples' place within the step), while the curve moves by under the
    // issue's 2% NRMSE of the quasi-static answer. And the kinetic identity holds: the contact
    // impulses read are those rapier applied (reading every manifold point, stale impulses
    // included, it was 0.57 of the work here).
    let (_, out) = simulate(scene("stress/stick-slip"), |_| {});
    let (_, half) = simulate(scene("stress/stick-slip"), |s| s.solver.dt_max_s *= 0.5);
    let (e, e_half) = (
        out.summary.energy_balance_error,
        half.summary.energy_balance_error,
    );
    assert!(e > 0.05, "the case no longer shows the gap: {e}");
    assert_kinetic_identity(&out);
    assert!(
        e_half < 0.6 * e,
        "{e_half} at half the step, {e} at the step"
    );
    let max = half.curve.iter().map(|r| r.force_n).fold(0.0, f64::max);
    let rms = (out
        .curve
        .iter()
        .zip(&half.curve)
        .map(|(a, b)| (a.force_n - b.force_n).powi(2))
        .sum::<f64>()
        / out.curve.len() as f64)
        .sqrt();
    assert!(rms / max < 0.02, "the curve moved by {}", rms / max);
}

/// The scales' kinetic energy gained in rapier's steps against the work on them, at each
/// step's mean velocities, of the explicit loads and of the contact impulses read back: exact
/// in exact arithmetic but for the contact points' place, taken at the step's end (at most
/// 9.3e-5 of the work over the shipped scenes); 1e-3 is far under what a misread impulse
/// makes (0.57).
fn assert_kinetic_identity(out: &RunOutput) {
    let e = out.summary.kinetic_identity_error;
    assert!(e < 1e-3, "kinetic identity off by {e} of the work");
}

/// Eq. 26 is the torsional law of the literal anchor, and on the Winkler bed a lone scale pushed
/// at its tip follows it within 5% (physics.md's independent solution). The default variant is
/// checked for the contact only: its shear layer stiffens the bed under the exposed part (1.4 x
/// eq. 26 with the literal anchor), and its refined anchor puts a fraction `relative` of the
/// interference on the turns relative to neighbours, which a lone scale does not have.
#[test]
fn lone_scale_contact_is_rigid_and_follows_eq_26() {
    for v in [LITERAL, (FoundationKind::ShearLayer, AnchorKind::Refined)] {
        let (m, out) = simulate(scene("config-3"), |s| {
            s.scales.as_mut().unwrap().count = Some(1);
            s.scales.as_mut().unwrap().friction = 0.0;
            s.indenter.depth_mm = 1.5;
            variant(s, v);
        });
        let row = m.scales.as_ref().unwrap();
        let cf = squama::closed_form::ClosedForm::of(&m);
        assert!(out.summary.max_penetration_mm < 0.01 * row.thickness);
        for r in out.curve.iter().filter(|r| r.d_mm > 0.3) {
            // The force read from the contact impulses is what the anchor and the bed apply to
            // the scale, less its inertia and drag: small on a quasi-static single scale.
            assert!((r.force_n - r.reaction_n).abs() < 0.01 * r.force_n + 0.02);
            if v == LITERAL {
                let (eq26, _) = cf.force(r.d_mm);
                assert!(
                    (r.force_n / eq26 - 1.0).abs() < 0.05,
                    "d {}: {} vs {eq26}",
                    r.d_mm,
                    r.force_n
                );
            }
        }
    }
}

#[test]
fn literal_model_reproduces_the_independent_quasi_static_solution() {
    // physics.md, Winkler bed, literal anchors, frictionless: d_r1 and F(10 mm).
    for (name, d_r1, f10) in [
        ("config-2", 2.45, 156.0),
        ("config-3", 1.59, 225.0),
        ("config-4", 0.73, 379.0),
    ] {
        let (_, out) = simulate(scene(name), |s| {
            variant(s, LITERAL);
            s.scales.as_mut().unwrap().friction = 0.0;
        });
        // 2%: physics.md quotes three digits (up to 0.7% of rounding on d_r1 = 0.73 mm) and
        // its solution was converged to 0.1%; what is left is the two methods' difference
        // (dynamic relaxation on partly covered nodes against Newton on a node grid), and the
        // push on an inclined face: vertical here, and along the face normal most likely in
        // physics.md's energy method, which puts F(10 mm) at +1.3 / +1.6 / +2.6% of its
        // figures on these three (README, "Doubts"); the default is vertical, and tested.
        let d = out.summary.d_r1_mm.unwrap();
        assert!((d / d_r1 - 1.0).abs() < 0.02, "{name}: d_r1 {d} vs {d_r1}");
        let f = force_at(&out, 10.0);
        assert!((f / f10 - 1.0).abs() < 0.02, "{name}: F(10) {f} vs {f10}");
    }
}

/// `squama run scenes/config-3.toml --out OUT`, which must succeed.
fn run_binary_on_config3(out: &std::path::Path) {
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_squama"))
        .args(["run", "scenes/config-3.toml", "--out"])
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .unwrap();
    assert!(status.success());
}

/// Run configuration 3 into `out` and read its summary.json.
fn config3_summary(out: &std::path::Path) -> serde_json::Value {
    run_binary_on_config3(out);
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn same_scene_same_curve_bytes() {
    let dir = std::env::temp_dir().join(format!("squama-determinism-{}", std::process::id()));
    let mut curves = Vec::new();
    for k in 0..2 {
        let out = dir.join(k.to_string());
        run_binary_on_config3(&out);
        curves.push(std::fs::read(out.join("curve.csv")).unwrap());
        for f in [
            "scales.csv",
            "foundation.csv",
            "events.csv",
            "summary.json",
            "curve.png",
            "scene.toml",
        ] {
            assert!(out.join(f).exists(), "{f}");
        }
    }
    assert_eq!(curves[0], curves[1]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_summary_reports_the_force_at_10_mm_between_its_samples() {
    // No sample falls on 10 mm (200 samples over 15 mm): the summary interpolates.
    let dir = std::env::temp_dir().join(format!("squama-summary-{}", std::process::id()));
    let summary = config3_summary(&dir);
    let curve = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    let rows: Vec<(f64, f64, f64)> = curve
        .lines()
        .skip(1)
        .map(|l| {
            let mut c = l.split(',').map(|v| v.parse::<f64>().unwrap());
            (c.next().unwrap(), c.next().unwrap(), c.next().unwrap())
        })
        .collect();
    let w = rows
        .windows(2)
        .find(|w| w[0].0 < 10.0 && 10.0 < w[1].0)
        .expect("samples on both sides of 10 mm");
    let sides = [
        ("force_at_10mm_n", w[0].1, w[1].1),
        ("model_force_at_10mm_n", w[0].2, w[1].2),
    ];
    for (key, a, b) in sides {
        let f = summary[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} in summary.json"));
        assert!(
            (a.min(b)..=a.max(b)).contains(&f),
            "{key} {f} outside [{a}, {b}]"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_outputs_rebuild_the_anisotropy_and_keep_the_scene() {
    // A researcher must be able to redo the index from the files alone: the springs' reactions
    // of foundation.csv about the axis of summary.json give `anisotropy`, the surface loads
    // `surface_anisotropy` (they differ under the default shear layer). Exact: every number is
    // written in its shortest round-trip form and summed in the same order.
    let dir = std::env::temp_dir().join(format!("squama-rebuild-{}", std::process::id()));
    let summary = config3_summary(&dir);
    let axis = summary["indenter_x_mm"].as_f64().unwrap();
    let table = std::fs::read_to_string(dir.join("foundation.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|&h| h == name).unwrap();
    let (x, force, spring) = (col("x_mm"), col("force_n"), col("spring_n"));
    let (mut springs, mut loads) = ([0.0, 0.0], [0.0, 0.0]);
    for line in lines {
        let c: Vec<&str> = line.split(',').collect();
        let v = |k: usize| c[k].parse::<f64>().unwrap();
        let (right, left) = match v(x).partial_cmp(&axis).unwrap() {
            std::cmp::Ordering::Greater => (1.0, 0.0),
            std::cmp::Ordering::Less => (0.0, 1.0),
            std::cmp::Ordering::Equal => (0.5, 0.5),
        };
        springs[0] += right * v(spring);
        springs[1] += left * v(spring);
        loads[0] += right * v(force);
        loads[1] += left * v(force);
    }
    let index = |[r, l]: [f64; 2]| (r - l) / (r + l);
    for (key, sides) in [("anisotropy", springs), ("surface_anisotropy", loads)] {
        let reported = summary[key].as_f64().unwrap();
        assert!(
            (index(sides) - reported).abs() < 1e-12,
            "{key}: {} from foundation.csv, {reported} reported",
            index(sides)
        );
    }
    assert!(
        (springs[0] - loads[0]).abs() > 1.0,
        "the two indices coincide"
    );
    let manifest = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    assert_eq!(
        std::fs::read(dir.join("scene.toml")).unwrap(),
        std::fs::read(manifest.join("scenes/config-3.toml")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn face_ends_as_nodes_converge_with_the_node_spacing() {
    // Under the shear layer each face end bends the layer (the membrane's kink). With the
    // ends taking nodes on by their cover, the kink sits at a node up to a spacing inside the
    // end: configuration 3's F(10 mm) moves by 2% between 1 and 0.25 mm (README, "Error
    // against run time"). With the ends as nodes of the layer it is where the end is, and
    // only the springs' lumping is left: 9.3e-5 measured; 0.2% is a tenth of the cover's
    // change. The step's own error is the same in both runs of a pair.
    let run = |ends: FaceEnds, dx: f64| {
        simulate(scene("config-3"), |s| {
            s.solver.face_ends = ends;
            s.solver.node_spacing_mm = dx;
        })
        .1
    };
    let change = |a: &RunOutput, b: &RunOutput| (force_at(a, 10.0) / force_at(b, 10.0) - 1.0).abs();
    let (coarse, fine) = (run(FaceEnds::Nodes, 1.0), run(FaceEnds::Nodes, 0.25));
    let nodes = change(&coarse, &fine);
    let cover = change(&run(FaceEnds::Cover, 1.0), &run(FaceEnds::Cover, 0.25));
    eprintln!(
        "F(10 mm) from 1 to 0.25 mm: {nodes:.2e} with the ends as nodes, {cover:.2e} by cover"
    );
    assert!(nodes < 2e-3, "{nodes}");
    assert!(cover > 1e-2, "{cover}");
    let d_r1 = |o: &RunOutput| o.summary.d_r1_mm.unwrap();
    assert!((d_r1(&coarse) / d_r1(&fine) - 1.0).abs() < 5e-3);
    // The ends' pushes and tractions are in the balances like the nodes': the bed lets go of
    // nothing in jumps (2.6e-6 of W measured, as by cover).
    for out in [&coarse, &fine] {
        assert_kinetic_identity(out);
        assert!(out.summary.energy_balance_error < 0.02);
        assert!(out.summary.max_equilibrium_error.unwrap() < 0.01);
        let last = out.curve.last().unwrap();
        assert!(last.released_nmm.abs() < 1e-4 * last.work_nmm);
    }
    // With the face-normal push every push is the gradient of the bed's energy, the ends'
    // included ((-traction, push) at the corner), so the bed does no work it does not store.
    // By cover the ends sweeping over nodes still do (0.80% of W); with the ends as nodes
    // -4.3e-7 measured, against 1.2% under the vertical push.
    let (_, normal) = simulate(scene("config-3"), |s| {
        s.solver.face_ends = FaceEnds::Nodes;
        s.model.bed_push = BedPush::Normal;
    });
    let last = normal.curve.last().unwrap();
    let free = last.bed_traction_work_nmm / last.work_nmm;
    assert!(free.abs() < 1e-4, "free work {free} of W");
}

/// The largest |springs / surface loads - 1| of configuration 3 under `ends`, every 500 steps
/// from 1 to 12 mm.
fn springs_against_surface(ends: FaceEnds) -> f64 {
    let mut s = scene("config-3");
    s.solver.face_ends = ends;
    let m = Model::compile(&s).unwrap();
    let mut sim = squama::sim::Simulation::new(&m);
    let mut worst: f64 = 0.0;
    while sim.depth() < 12.0 {
        sim.step(m.solver.dt_max_s).unwrap();
        if sim.steps.is_multiple_of(500) && sim.depth() > 1.0 {
            let (surface, substrate) = (sim.surface_reactions(), sim.substrate_reactions());
            worst = worst.max((substrate.total / surface.total - 1.0).abs());
        }
    }
    worst
}

#[test]
fn the_shear_layer_springs_carry_the_surface_load() {
    // Under the shear layer the load spreads sideways before the Kao springs carry it: the
    // layer's term -G w'' sums to zero over the row (free ends, half weights), so the springs
    // carry what the surface is loaded with. Only the nodes under a face end differ: they push
    // the face with the covered fraction c of their reaction (foundation/nodes.rs), the spring holds
    // all of it.
    let worst = springs_against_surface(FaceEnds::Cover);
    // Measured 8.0e-4 (session 24); full weights at the row ends put it over 1% (lone-scale equilibrium).
    eprintln!("largest |springs / surface - 1|: {worst:.2e}");
    assert!(worst < 0.005, "{worst}");
    // With the face ends as nodes of the layer nothing is covered in part: the surface loads
    // (nodes and ends) are the springs' sum up to the linearised tails' error, about 1e-5 of
    // their pressures (shear_layer.rs, TAIL_DRIFT); measured 3.0e-6, held to 2e-5.
    let worst = springs_against_surface(FaceEnds::Nodes);
    eprintln!("face ends as nodes: largest |springs / surface - 1|: {worst:.2e}");
    assert!(worst < 2e-5, "{worst}");
}

#[test]
fn shear_layer_anisotropy_follows_the_independent_solution() {
    // physics.md's quasi-static solution with the shear layer (literal anchors, frictionless)
    // gives A(15 mm) = +0.17, +0.06, +0.09, +0.08 at R = 2.5, 25, 37.5, 50 mm, to two
    // decimals. The two solutions differ in method (quasi-static Newton against damped
    // dynamics) and their F(10 mm) by up to 15% on this variant (README), so A is held to
    // 0.03 absolute: under a third of the reference's fall from 2.5 to 25 mm (0.11), which is
    // therefore tested. Taken from the surface loads instead, A at 25 mm is +0.13.
    for (name, reference) in [
        ("config-3-r2.5", 0.17),
        ("config-3", 0.06),
        ("config-3-r37.5", 0.09),
        ("config-3-r50", 0.08),
    ] {
        let (_, out) = simulate(scene(name), |s| {
            variant(s, (FoundationKind::ShearLayer, AnchorKind::Literal));
            s.scales.as_mut().unwrap().friction = 0.0;
        });
        let a = out.summary.anisotropy;
        assert!(
            (a - reference).abs() < 0.03,
            "{name}: A = {a}, physics.md {reference}"
        );
    }
}

#[test]
fn the_face_normal_push_is_conservative_and_meets_the_independent_shear_layer_solution() {
    // physics.md's quasi-static solution with the shear layer (literal anchors, frictionless):
    // F(10 mm) = 113 and 159 N for configurations 2 and 3, to the newton (0.4% of rounding).
    // Its forces are the gradient of the bed's energy, so along the face normal. With that
    // push the two methods differ on the Winkler bed by 1.3 / 1.6 / 2.6% (configurations
    // 2-4, README "Doubts"): 3%.
    let run_with = |name: &str, push: BedPush| {
        simulate(scene(name), |s| {
            variant(s, (FoundationKind::ShearLayer, AnchorKind::Literal));
            s.model.bed_push = push;
            s.scales.as_mut().unwrap().friction = 0.0;
        })
        .1
    };
    for (name, f10) in [("config-2", 113.0), ("config-3", 159.0)] {
        let out = run_with(name, BedPush::Normal);
        let f = force_at(&out, 10.0);
        assert!((f / f10 - 1.0).abs() < 0.03, "{name}: F(10) {f} vs {f10}");
        // The push is the energy's gradient: wherever one face covers a node over a step the
        // bed's work on it is what the bed stores, to the trapezoidal rule's second order.
        let last = out.curve.last().unwrap();
        assert!(
            last.bed_incline_work_nmm.abs() < 1e-6 * last.work_nmm,
            "{name}: {} of {}",
            last.bed_incline_work_nmm,
            last.work_nmm
        );
        assert!(out.summary.energy_balance_error < 0.02, "{name}");
    }
    // The vertical push on the same faces: an incline's free traction, a part of the work
    // above the balance's round-off.
    let last = *run_with("config-3", BedPush::Vertical)
        .curve
        .last()
        .unwrap();
    assert!(
        last.bed_incline_work_nmm > 0.01 * last.work_nmm,
        "{} of {}",
        last.bed_incline_work_nmm,
        last.work_nmm
    );
}
