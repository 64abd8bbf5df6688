//! The `squama` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use squama::closed_form::ClosedForm;
use squama::model::Model;
use squama::scene::{AnchorKind, BedPush, FoundationKind};

/// Exit status for a scene that is not valid input.
const EXIT_BAD_INPUT: u8 = 2;

#[derive(Parser)]
#[command(
    name = "squama",
    version,
    about = "Fish-scale armour on a Kao-Winkler substrate under a rigid cylinder",
    long_about = "Fish-scale armour on a Kao-Winkler substrate under a rigid cylinder.\n\n\
        Scenes are TOML files (see README.md); units are mm, N, MPa and s. \
        A scene that is not valid input exits with status 2 and says which file, field and why."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check scenes and print the derived model constants.
    Validate {
        /// Scene files.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
    },
    /// Print the thesis' closed-form curve (eq. 13 unscaled, eq. 36 scaled) as CSV
    /// `d_mm,force_n,regime` from d = 0 to the scene's depth (regime 0 = unscaled).
    Model {
        /// Scene file.
        scene: PathBuf,
        /// Number of points, both ends included.
        #[arg(long, default_value_t = 101)]
        points: usize,
    },
    /// Fit the refined anchor's global constant `relative` in least squares against eq. 36
    /// and eq. 19 of the given scenes (physics.md: configurations 2-4 only), and print it
    /// (the other, `lateral`, is derived).
    Calibrate {
        /// Scene files (the fit uses each scene's foundation variant, with the refined anchor).
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Golden-section steps after the scan of relative = 0, 0.1, ..., 1, around its best value.
        #[arg(long, default_value_t = 12)]
        iterations: usize,
    },
    /// Run scenes (default: every scene in scenes/) in parallel and print a markdown table of
    /// each result against the closed form; also write it as CSV. Exit status 1 when a result
    /// breaks the tolerances its scene declares in `[check]`.
    Check {
        /// Scene files.
        scenes: Vec<PathBuf>,
        /// Run every scene with this foundation variant (winkler | shear_layer).
        #[arg(long)]
        foundation: Option<String>,
        /// Run every scene with this anchor variant (literal | refined).
        #[arg(long)]
        anchor: Option<String>,
        /// Run every scene with this scale friction coefficient.
        #[arg(long, allow_negative_numbers = true)]
        friction: Option<f64>,
        /// Run every scene with this direction of the bed's push (vertical | normal).
        #[arg(long)]
        bed_push: Option<String>,
        /// Where to write the CSV table.
        #[arg(long, default_value = "out/check.csv")]
        csv: PathBuf,
    },
    /// Error against run time: run the scene over a ladder of numerical settings (time step,
    /// drive speed, node spacing, PGS iterations, alone and together; 14 runs, one at a time)
    /// and write converge.csv, converge.md and converge.png into the output folder.
    Converge {
        /// Scene file.
        scene: PathBuf,
        /// Output folder; default out/<scene name>/.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Simulate a scene and write curve.csv, scales.csv, foundation.csv, events.csv,
    /// summary.json, curve.png and a copy of the scene (scene.toml) into the output folder
    /// (each written whole, then renamed into place; nothing is written when the run fails).
    /// Exit status 2 for bad input or an unstable run.
    Run {
        /// Scene file.
        scene: PathBuf,
        /// Output folder; default out/<scene name>/.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write a rerun recording of the scales' motion to this .rrd file (needs a build
        /// with `--features rerun`).
        #[arg(long, value_name = "FILE.rrd")]
        rerun: Option<PathBuf>,
        /// Record one frame every this many steps (the default keeps a default run's file
        /// under 20 MB).
        #[arg(long, default_value_t = 100, requires = "rerun")]
        rerun_every: u64,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Validate { scenes } => validate(&scenes),
        Command::Model { scene, points } => model_curve(&scene, points),
        Command::Run {
            scene,
            out,
            rerun,
            rerun_every,
        } => run(&scene, out, rerun, rerun_every),
        Command::Calibrate { scenes, iterations } => calibrate(&scenes, iterations),
        Command::Converge { scene, out } => converge(&scene, out),
        Command::Check {
            scenes,
            foundation,
            anchor,
            friction,
            bed_push,
            csv,
        } => check(scenes, (foundation, anchor, bed_push), friction, &csv),
    }
}

/// Load a scene, or print why not and give the bad-input exit status.
fn load(scene: &std::path::Path) -> Result<Model, ExitCode> {
    Model::load(scene).map_err(|e| {
        eprintln!("{e}");
        ExitCode::from(EXIT_BAD_INPUT)
    })
}

fn validate(scenes: &[PathBuf]) -> ExitCode {
    let mut bad = false;
    for path in scenes {
        match Model::load(path) {
            Ok(model) => {
                print!("{}", describe(path, &model));
                for w in squama::warnings::of_model(&model) {
                    eprintln!("{}: warning: {w}", path.display());
                }
            }
            Err(e) => {
                eprintln!("{e}");
                bad = true;
            }
        }
    }
    if bad {
        ExitCode::from(EXIT_BAD_INPUT)
    } else {
        ExitCode::SUCCESS
    }
}

fn describe(path: &std::path::Path, m: &Model) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let mat = &m.material;
    let f = &m.foundation;
    let _ = writeln!(s, "{}: ok", path.display());
    let _ = writeln!(s, "  name: {}", m.name);
    let _ = writeln!(
        s,
        "  material: {} E = {} MPa, C_d = {}, n = {}, zeta = {:.6}{}",
        mat.name,
        mat.e_mpa,
        fmt6(mat.c_d),
        fmt6(mat.n),
        mat.zeta,
        mat.test_rate_mm_s
            .map_or(String::new(), |r| format!(" (test rate {r} mm/s)"))
    );
    let _ = writeln!(
        s,
        "  substrate: {} x {} mm, width h = {} mm",
        m.substrate.length, m.substrate.depth, m.substrate.width
    );
    let layer = match f.kind {
        FoundationKind::ShearLayer => format!(
            ", G_p = {:.4} N/mm, face ends {}",
            f.shear,
            match m.solver.face_ends {
                squama::scene::FaceEnds::Cover => "by cover",
                squama::scene::FaceEnds::Nodes => "as nodes",
            }
        ),
        FoundationKind::Winkler => String::new(),
    };
    let _ = writeln!(
        s,
        "  foundation: {}, K = {:.6} MPa/mm^m, m = {:.6} (exact-circle fit at R_ref = {} mm), \
         regularised below w = {} mm{layer}, {} push on inclined faces",
        f.kind.name(),
        f.law.k,
        f.law.m,
        f.reference_radius,
        f.law.w_reg,
        f.push.name()
    );
    let a = &m.anchor;
    let _ = match a.kind {
        squama::scene::AnchorKind::Literal => writeln!(
            s,
            "  anchor: literal (eqs. 26-28; lateral ratio {})",
            a.lateral_ratio
        ),
        squama::scene::AnchorKind::Refined => writeln!(
            s,
            "  anchor: refined (relative interference {} calibrated, lateral ratio {:.4} derived)",
            a.refinement.relative,
            squama::anchor::EDGEWISE_OVER_BROADSIDE
        ),
    };
    match &m.scales {
        None => {
            let _ = writeln!(s, "  scales: none (unscaled)");
        }
        Some(r) => {
            let _ = writeln!(
                s,
                "  scales: {} x (l_s = {}, l_e = {}, L_s = {}, t = {}) mm, delta = {} mm, \
                 theta = {} deg, friction = {}",
                r.exits.len(),
                r.exposed,
                r.embedded,
                r.total(),
                r.thickness,
                r.spacing,
                fmt6(r.angle.to_degrees()),
                r.friction
            );
            let _ = writeln!(
                s,
                "  derived: eta = {:.4}, l_r = {} mm, gap = {:.4} mm, footprint = {:.4} mm",
                r.eta(),
                r.rotational_length(),
                r.gap(),
                r.footprint()
            );
            let exits: Vec<String> = r.exits.iter().map(|x| format!("{x:.3}")).collect();
            let _ = writeln!(s, "  exit points x_i (mm): {}", exits.join(", "));
        }
    }
    let i = &m.indenter;
    let _ = writeln!(
        s,
        "  indenter: R = {} mm, depth = {} mm, axis x = {:.4} mm",
        i.radius, i.depth, i.x
    );
    let cf = ClosedForm::of(m);
    if let Some(d) = cf.d_r1() {
        let _ = writeln!(s, "  closed form: d_r1 = {d:.4} mm (eq. 19)");
    }
    let _ = writeln!(
        s,
        "  closed form: F({} mm) = {:.3} N",
        i.depth,
        cf.force(i.depth).0
    );
    s
}

fn fmt6(x: f64) -> String {
    let s = format!("{x:.6}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn model_curve(scene: &std::path::Path, points: usize) -> ExitCode {
    if !(2..=squama::model::MAX_SAMPLES).contains(&points) {
        eprintln!(
            "squama model: --points must lie in [2, {}] (got {points})",
            squama::model::MAX_SAMPLES
        );
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    let model = match load(scene) {
        Ok(m) => m,
        Err(code) => return code,
    };
    let cf = ClosedForm::of(&model);
    let mut out = String::from("d_mm,force_n,regime\n");
    for (d, f, r) in cf.curve(model.indenter.depth, points) {
        out.push_str(&format!("{d},{f},{r}\n"));
    }
    print!("{out}");
    ExitCode::SUCCESS
}

fn run(
    scene: &std::path::Path,
    out: Option<PathBuf>,
    rerun: Option<PathBuf>,
    rerun_every: u64,
) -> ExitCode {
    use std::io::IsTerminal;
    #[cfg(not(feature = "rerun"))]
    if let Some(path) = &rerun {
        eprintln!(
            "squama run: --rerun {}: this squama was built without rerun support; build it \
             with `cargo build --release --features rerun` (6 minutes or more from clean) and run \
             `cargo run --release --features rerun -- run SCENE --rerun FILE.rrd`",
            path.display()
        );
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    // Read once: the copy written with the outputs is the very text that ran.
    let loaded = Model::load_with_text(scene).map(|(m, t)| (m, t.into_bytes()));
    let (model, scene_text) = match loaded {
        Ok(x) => x,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    };
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&model.name));
    if let Err(code) = out_is_a_folder(&format!("run --out {}", dir.display()), &dir) {
        return code;
    }
    #[cfg(feature = "rerun")]
    let mut recorder = match rerun
        .as_ref()
        .map(|p| squama::recording::Recorder::create(p, &model, rerun_every))
        .transpose()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("squama run: {e}");
            return ExitCode::FAILURE;
        }
    };
    #[cfg(not(feature = "rerun"))]
    let _ = (rerun, rerun_every);
    let tty = std::io::stderr().is_terminal();
    let start = std::time::Instant::now();
    let mut progress = progress_bar(&model.name, tty);
    #[cfg(feature = "rerun")]
    let result = squama::run::run_observed(&model, &mut progress, &mut |sim| {
        if let Some(r) = recorder.as_mut() {
            r.observe(sim);
        }
    });
    #[cfg(not(feature = "rerun"))]
    let result = squama::run::run(&model, &mut progress);
    if tty {
        eprintln!();
    }
    let wall = start.elapsed().as_secs_f64();
    let output = match result {
        Ok(o) => o,
        Err(squama::sim::Unstable(why)) => {
            #[cfg(feature = "rerun")]
            if let Some(r) = recorder {
                r.discard();
            }
            eprintln!(
                "{}: run stopped, unstable: {why}; nothing written to {}",
                scene.display(),
                dir.display()
            );
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    };
    if let Err(e) = squama::output::write_run(&dir, &scene_text, &model, &output, wall) {
        eprintln!("squama run: {e}");
        return ExitCode::FAILURE;
    }
    #[cfg(feature = "rerun")]
    if let (Some(r), Some(path)) = (recorder, &rerun) {
        match r.finish() {
            Ok(frames) => eprintln!("{}: {frames} frames", path.display()),
            Err(e) => {
                eprintln!("squama run: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    report(&model, &output.summary, wall, &dir);
    ExitCode::SUCCESS
}

/// A 40-column progress bar on standard error, drawn only on a terminal.
fn progress_bar(name: &str, tty: bool) -> impl FnMut(f64) + '_ {
    use std::io::Write;
    let mut shown = 0usize;
    move |f: f64| {
        let bars = (f * 40.0) as usize;
        if tty && bars != shown {
            shown = bars;
            eprint!("\r{name} [{:<40}] {:3.0}%", "=".repeat(bars), f * 100.0);
            let _ = std::io::stderr().flush();
        }
    }
}

/// The one-line result of a run, and its warnings (`squama::warnings`).
fn report(model: &Model, s: &squama::run::Summary, wall: f64, dir: &std::path::Path) {
    let fmt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3}"));
    // The result on standard output, for a script; progress and warnings on standard error.
    let d_r1 = if model.scales.is_some() {
        format!(
            "d_r1 {} mm (eq. 19: {})",
            fmt(s.d_r1_mm),
            fmt(s.model_d_r1_mm)
        )
    } else {
        "unscaled".to_string()
    };
    println!(
        "{}: ok, {d_r1}, NRMSE {:.2}%, anisotropy {:+.3}, {} steps, {:.2} s -> {}",
        model.name,
        100.0 * s.nrmse,
        s.anisotropy,
        s.steps,
        wall,
        dir.display()
    );
    for w in &s.warnings {
        eprintln!("{}: warning: {w}", model.name);
    }
}

fn calibrate(scenes: &[PathBuf], iterations: usize) -> ExitCode {
    let mut models = Vec::new();
    for p in scenes {
        match load(p) {
            Ok(m) if m.scales.is_none() => {
                eprintln!(
                    "{}: unscaled: the refined anchor's constant is fitted on scaled scenes only",
                    p.display()
                );
                return ExitCode::from(EXIT_BAD_INPUT);
            }
            // The fit sets the refined anchor's constant on every trial: a scene that runs
            // another anchor would be fitted as what it is not.
            Ok(m) if m.anchor.kind != AnchorKind::Refined => {
                eprintln!(
                    "{}: model.anchor = \"{}\": calibrate fits the refined anchor's constant, so \
                     a scene must run that anchor (remove model.anchor, or set it to \"refined\")",
                    p.display(),
                    m.anchor.kind.name()
                );
                return ExitCode::from(EXIT_BAD_INPUT);
            }
            Ok(m) => models.push(m),
            Err(code) => return code,
        }
    }
    let names: Vec<&str> = models.iter().map(|m| m.name.as_str()).collect();
    let cols: Vec<String> = names
        .iter()
        .map(|n| format!("{n}_nrmse,{n}_d_r1_error"))
        .collect();
    println!("relative,lateral,{}", cols.join(","));
    let (best, errs) = squama::calibrate::fit(&models, iterations, &mut |r, e| {
        let e: Vec<String> = e.iter().map(|x| format!("{:.5},{:.5}", x.0, x.1)).collect();
        println!(
            "{:.5},{:.5},{}",
            r.relative,
            squama::anchor::EDGEWISE_OVER_BROADSIDE,
            e.join(",")
        );
    });
    let e: Vec<String> = errs
        .iter()
        .map(|x| format!("{:.2}% ({:+.1}%)", 100.0 * x.0, 100.0 * x.1))
        .collect();
    println!(
        "best: relative = {:.4}, lateral = {:.4}; NRMSE (d_r1 error) {}",
        best.relative,
        squama::anchor::EDGEWISE_OVER_BROADSIDE,
        e.join(", ")
    );
    ExitCode::SUCCESS
}

/// A TOML enum value from the command line, parsed as the scene file would parse it.
fn parse_variant<T: serde::de::DeserializeOwned>(
    flag: &str,
    v: Option<String>,
) -> Result<Option<T>, String> {
    #[derive(serde::Deserialize)]
    struct W<T> {
        v: T,
    }
    v.map(|v| {
        toml::from_str::<W<T>>(&format!("v = {v:?}"))
            .map(|w| w.v)
            .map_err(|e| format!("--{flag} {v}: {}", e.message()))
    })
    .transpose()
}

/// `check`'s flags, validated before anything runs: what they change in every scene.
struct Overrides {
    foundation: Option<FoundationKind>,
    anchor: Option<AnchorKind>,
    bed_push: Option<BedPush>,
    friction: Option<f64>,
}

impl Overrides {
    fn parse(
        (foundation, anchor, bed_push): (Option<String>, Option<String>, Option<String>),
        friction: Option<f64>,
        csv: &std::path::Path,
    ) -> Result<Overrides, String> {
        if let Some(mu) = friction.filter(|mu| !(mu.is_finite() && *mu >= 0.0)) {
            return Err(format!("--friction {mu}: must be a finite number >= 0"));
        }
        if csv.is_dir() {
            return Err(format!(
                "--csv {}: is a folder, give a file name",
                csv.display()
            ));
        }
        Ok(Overrides {
            foundation: parse_variant("foundation", foundation)?,
            anchor: parse_variant("anchor", anchor)?,
            bed_push: parse_variant("bed-push", bed_push)?,
            friction,
        })
    }

    fn apply(&self, s: &mut squama::scene::Scene) {
        if let Some(f) = self.foundation {
            s.model.foundation = f;
        }
        if let Some(a) = self.anchor {
            s.model.anchor = a;
        }
        if let Some(p) = self.bed_push {
            s.model.bed_push = p;
        }
        if let (Some(mu), Some(sc)) = (self.friction, s.scales.as_mut()) {
            sc.friction = mu;
        }
    }

    fn is_empty(&self) -> bool {
        self.describe().is_empty()
    }

    fn describe(&self) -> String {
        [
            self.foundation
                .map(|f| format!("--foundation {}", f.name())),
            self.anchor.map(|a| format!("--anchor {}", a.name())),
            self.bed_push.map(|p| format!("--bed-push {}", p.name())),
            self.friction.map(|mu| format!("--friction {mu}")),
        ]
        .into_iter()
        .flatten()
        .collect::<Vec<_>>()
        .join(" ")
    }
}

fn check(
    mut scenes: Vec<PathBuf>,
    variant_flags: (Option<String>, Option<String>, Option<String>),
    friction: Option<f64>,
    csv: &std::path::Path,
) -> ExitCode {
    use squama::scene::Scene;
    if scenes.is_empty() {
        let mut found: Vec<PathBuf> = std::fs::read_dir("scenes")
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        // By name: config-1 before config-1-r2.5 ('-' sorts before '.').
        found.sort_by(|a, b| a.file_stem().cmp(&b.file_stem()));
        if found.is_empty() {
            eprintln!("squama check: no scene files given, and no scenes/*.toml here");
            return ExitCode::from(EXIT_BAD_INPUT);
        }
        scenes = found;
    }
    let overrides = match Overrides::parse(variant_flags, friction, csv) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("squama check: {e} (nothing run)");
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    };
    let mut models = Vec::new();
    let mut bad = false;
    for path in &scenes {
        let compiled = Scene::load(path).and_then(|mut s| {
            overrides.apply(&mut s);
            Model::compile(&s).map_err(|errors| squama::error::SceneError::Invalid {
                file: path.clone(),
                errors,
            })
        });
        match compiled {
            Ok(m) => models.push((path.clone(), m)),
            Err(e) => {
                eprintln!("{e}");
                // The file does not hold the flags' values: name them with its errors.
                let invalid = matches!(e, squama::error::SceneError::Invalid { .. });
                if invalid && !overrides.is_empty() {
                    eprintln!("  (the scene as changed by {})", overrides.describe());
                }
                bad = true;
            }
        }
    }
    if bad {
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    let dir = csv
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    if let Err(code) = out_is_a_folder(&format!("check --csv {}", csv.display()), dir) {
        return code;
    }
    let rows = squama::check::run_all(models, squama::check::threads());
    print!("{}", squama::check::markdown(&rows));
    for (path, row) in scenes.iter().zip(&rows) {
        if let Ok((out, _)) = &row.result {
            for w in &out.summary.warnings {
                eprintln!("{}: warning: {w}", path.display());
            }
        }
    }
    // Written whole, then renamed into place, as a run's outputs are.
    let name = csv.file_name().map(|n| n.to_string_lossy().into_owned());
    let written = match &name {
        Some(name) => squama::output::write_all(
            dir,
            &[(name.as_str(), squama::check::csv(&rows).into_bytes())],
        ),
        None => Err(format!("{}: not a file name", csv.display())),
    };
    if let Err(e) = written {
        eprintln!("squama check: --csv: {e}");
        return ExitCode::FAILURE;
    }
    // Exit 1 when a result breaks the tolerances its scene declares (an expected instability
    // is not a failure).
    if rows.iter().any(|r| !r.violations.is_empty()) {
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

/// An `--out` that names a file, or lies inside one, is refused before anything runs.
/// Refuse, before anything runs, an output folder that cannot be written: under a file, or
/// where the nearest folder that exists takes no new file (tried with an empty one, removed).
fn out_is_a_folder(what: &str, dir: &std::path::Path) -> Result<(), ExitCode> {
    let refuse = |why: String| {
        eprintln!("squama {what}: {why}; nothing run");
        Err(ExitCode::from(EXIT_BAD_INPUT))
    };
    if let Some(file) = dir.ancestors().find(|p| p.exists() && !p.is_dir()) {
        return refuse(format!("{} is a file, not a folder", file.display()));
    }
    let base = dir
        .ancestors()
        .find(|p| p.is_dir())
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    let probe = base.join(format!(".squama-probe-{}", std::process::id()));
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => refuse(format!("cannot write into {}: {e}", base.display())),
    }
}

fn converge(scene: &std::path::Path, out: Option<PathBuf>) -> ExitCode {
    let model = match load(scene) {
        Ok(m) => m,
        Err(code) => return code,
    };
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&model.name));
    if let Err(code) = out_is_a_folder(&format!("converge --out {}", dir.display()), &dir) {
        return code;
    }
    let measured = match squama::converge::run(&model, &mut |line| eprintln!("{line}")) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("squama converge: {e}; nothing written");
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    };
    let md = squama::converge::markdown(&measured);
    print!("{md}");
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("squama converge: {}: {e}", dir.display());
        return ExitCode::FAILURE;
    }
    let png = dir.join(format!(".converge.tmp-{}.png", std::process::id()));
    let png_bytes = squama::converge::png(&png, &model.name, &measured)
        .and_then(|_| std::fs::read(&png).map_err(|e| e.to_string()));
    let _ = std::fs::remove_file(&png);
    let png_bytes = match png_bytes {
        Ok(b) => b,
        Err(e) => {
            eprintln!("squama converge: {e}");
            return ExitCode::FAILURE;
        }
    };
    let files = [
        (
            "converge.csv",
            squama::converge::csv(&measured).into_bytes(),
        ),
        ("converge.md", md.into_bytes()),
        ("converge.png", png_bytes),
    ];
    if let Err(e) = squama::output::write_all(&dir, &files) {
        eprintln!("squama converge: {e}");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
