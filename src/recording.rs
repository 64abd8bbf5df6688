//! rerun visual logs of a run (cargo feature `rerun`). The recorder only reads the simulation.
//!
//! Entities (positions in mm, logged as (x, -y) because rerun's 2D views draw y downwards, so
//! that up is up on screen):
//! - `scene/scales`: each scale as a closed outline, coloured from blue (no load) to red (the
//!   largest contact force on any scale so far);
//! - `scene/indenter`: the cylinder's outline;
//! - `scene/foundation/surface`: the deformed surface through the nodes;
//! - `scene/foundation/pressure`: node pressures as upward arrows, 20 mm per MPa;
//! - `scene/anchors`: the anchors' joints, radius growing with their reaction;
//! - `scene/contacts/indenter` and `scene/contacts/scales`: contact points with force arrows,
//!   0.05 mm per N (indenter-scale orange, scale-scale green);
//! - `plots/force/simulated`, `plots/force/closed_form` (N), `plots/rotation/scale_<i>` (deg).
//!
//! Time lines: `step` and `depth_um` (indentation from first contact, in micrometres).

use std::path::{Path, PathBuf};

use rerun::{Arrows2D, Color, LineStrips2D, Points2D, RecordingStream, Scalars, SeriesLines};

use crate::closed_form::ClosedForm;
use crate::sim::Simulation;

/// Logged arrow lengths.
const PRESSURE_MM_PER_MPA: f64 = 20.0;
const FORCE_MM_PER_N: f64 = 0.05;

/// Writes a recording to a temporary file, renamed into place by [`Recorder::finish`].
pub struct Recorder {
    rec: RecordingStream,
    path: PathBuf,
    tmp: PathBuf,
    every: u64,
    closed_form: ClosedForm,
    max_load: f64,
    pub frames: u64,
}

fn p(x: f64, y: f64) -> [f32; 2] {
    [x as f32, -y as f32]
}

impl Recorder {
    /// Start a recording of `model` into `path`, one frame every `every` steps.
    pub fn create(path: &Path, model: &crate::model::Model, every: u64) -> Result<Self, String> {
        let tmp = path.with_extension("rrd.tmp");
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
        }
        let rec = rerun::RecordingStreamBuilder::new("squama")
            .save(&tmp)
            .map_err(|e| format!("{}: cannot record: {e}", tmp.display()))?;
        let log = |r: Result<(), rerun::RecordingStreamError>| r.map_err(|e| e.to_string());
        log(rec.log_static(
            "plots/force/simulated",
            &SeriesLines::new()
                .with_names(["squama"])
                .with_colors([Color::from_rgb(30, 90, 220)]),
        ))?;
        log(rec.log_static(
            "plots/force/closed_form",
            &SeriesLines::new()
                .with_names(["closed form"])
                .with_colors([Color::from_rgb(220, 40, 40)]),
        ))?;
        Ok(Recorder {
            rec,
            path: path.to_path_buf(),
            tmp,
            every: every.max(1),
            closed_form: ClosedForm::of(model),
            max_load: 0.0,
            frames: 0,
        })
    }

    /// Log a frame if this step is one of every `every`.
    pub fn observe(&mut self, sim: &Simulation) {
        if sim.steps.is_multiple_of(self.every) {
            // A frame that fails to log is dropped; the run itself goes on.
            let _ = self.frame(sim);
        }
    }

    fn frame(&mut self, sim: &Simulation) -> Result<(), rerun::RecordingStreamError> {
        let rec = &self.rec;
        let d = sim.depth();
        rec.set_time_sequence("step", sim.steps as i64);
        rec.set_time_sequence("depth_um", (d * 1000.0).round() as i64);
        self.frames += 1;

        let model = sim.model();
        let n = sim.scale_count();
        if n > 0 {
            let loads: Vec<f64> = sim
                .contacts
                .iter()
                .map(|c| c.indenter + c.left + c.right)
                .collect();
            self.max_load = loads.iter().cloned().fold(self.max_load, f64::max);
            let strips: Vec<Vec<[f32; 2]>> = (0..n)
                .map(|i| {
                    let c = sim.scale_corners(i);
                    let mut v: Vec<[f32; 2]> = c.iter().map(|&(x, y)| p(x, y)).collect();
                    v.push(p(c[0].0, c[0].1));
                    v
                })
                .collect();
            let colors: Vec<Color> = loads
                .iter()
                .map(|&l| {
                    let t = if self.max_load > 0.0 {
                        l / self.max_load
                    } else {
                        0.0
                    };
                    Color::from_rgb((40.0 + 215.0 * t) as u8, 60, (230.0 * (1.0 - t)) as u8)
                })
                .collect();
            rec.log(
                "scene/scales",
                &LineStrips2D::new(strips).with_colors(colors),
            )?;
            let joints: Vec<[f32; 2]> = (0..n)
                .map(|i| {
                    let (x, y) = sim.anchor_point(i);
                    p(x, y)
                })
                .collect();
            let radii: Vec<f32> = sim
                .anchors
                .iter()
                .map(|a| (0.3 + 0.02 * a.fx.hypot(a.fy)) as f32)
                .collect();
            rec.log("scene/anchors", &Points2D::new(joints).with_radii(radii))?;
            for i in 0..n {
                rec.log(
                    format!("plots/rotation/scale_{i}"),
                    &Scalars::single(sim.anchors[i].rotation.to_degrees()),
                )?;
            }
        }

        let ind = model.indenter;
        let circle: Vec<[f32; 2]> = (0..=64)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 64.0;
                p(
                    ind.x + ind.radius * a.cos(),
                    sim.y_axis + ind.radius * a.sin(),
                )
            })
            .collect();
        rec.log("scene/indenter", &LineStrips2D::new([circle]))?;

        let nodes = &sim.nodes;
        let surface: Vec<[f32; 2]> = (0..nodes.len())
            .map(|j| p(nodes.x(j), -sim.node_deflection(j)))
            .collect();
        rec.log("scene/foundation/surface", &LineStrips2D::new([surface]))?;
        let area = nodes.dx * model.substrate.width;
        let (mut origins, mut vectors) = (Vec::new(), Vec::new());
        for j in 0..nodes.len() {
            let f = sim.node_force(j);
            if f > 0.0 {
                origins.push(p(nodes.x(j), -sim.node_deflection(j)));
                vectors.push([0.0, -(PRESSURE_MM_PER_MPA * f / area) as f32]);
            }
        }
        rec.log(
            "scene/foundation/pressure",
            &Arrows2D::from_vectors(vectors).with_origins(origins),
        )?;
        // Face ends that are nodes of the shear layer push their faces with a point force.
        if !nodes.ends.is_empty() {
            let (mut origins, mut vectors) = (Vec::new(), Vec::new());
            for end in nodes.ends.iter().filter(|e| e.on) {
                origins.push(p(end.x, end.y));
                vectors.push([0.0, -(FORCE_MM_PER_N * end.force) as f32]);
            }
            rec.log(
                "scene/foundation/face_ends",
                &Arrows2D::from_vectors(vectors).with_origins(origins),
            )?;
        }

        let (mut oi, mut vi, mut os, mut vs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        sim.for_each_contact(|c| {
            let (o, v) = (
                p(c.x, c.y),
                [
                    (FORCE_MM_PER_N * c.fx) as f32,
                    -(FORCE_MM_PER_N * c.fy) as f32,
                ],
            );
            if c.with_indenter {
                oi.push(o);
                vi.push(v);
            } else {
                os.push(o);
                vs.push(v);
            }
        });
        rec.log(
            "scene/contacts/indenter",
            &Arrows2D::from_vectors(vi)
                .with_origins(oi)
                .with_colors([Color::from_rgb(240, 140, 20)]),
        )?;
        rec.log(
            "scene/contacts/scales",
            &Arrows2D::from_vectors(vs)
                .with_origins(os)
                .with_colors([Color::from_rgb(30, 170, 60)]),
        )?;

        rec.log("plots/force/simulated", &Scalars::single(sim.force()))?;
        rec.log(
            "plots/force/closed_form",
            &Scalars::single(self.closed_form.force(d.max(0.0)).0),
        )?;
        Ok(())
    }

    /// Flush and move the recording into place.
    pub fn finish(self) -> Result<u64, String> {
        self.rec
            .flush_blocking()
            .map_err(|e| format!("{}: {e}", self.tmp.display()))?;
        drop(self.rec);
        std::fs::rename(&self.tmp, &self.path)
            .map_err(|e| format!("{}: cannot rename: {e}", self.path.display()))?;
        Ok(self.frames)
    }

    /// Drop a failed recording.
    pub fn discard(self) {
        drop(self.rec);
        let _ = std::fs::remove_file(&self.tmp);
    }
}
