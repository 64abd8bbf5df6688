//! The stepping loop allocates nothing after set-up: a counting global allocator around many
//! steps of a busy configuration-3 state. rapier's own step, with the loads and the indenter's
//! target set, allocates a few small buffers per step (printed); squama's work around it
//! (foundation, shear layer, anchors, contacts, time step) allocates none, which is what is
//! asserted: a full step allocates no more than rapier's step on the same inputs.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_allocates_nothing_after_set_up() {
    // Both ways of meeting the shear layer at a face end (`solver.face_ends`).
    for ends in [
        squama::scene::FaceEnds::Cover,
        squama::scene::FaceEnds::Nodes,
    ] {
        steps_allocate_no_more_than_rapier(ends);
    }
}

fn steps_allocate_no_more_than_rapier(ends: squama::scene::FaceEnds) {
    let path = format!("{}/scenes/config-3.toml", env!("CARGO_MANIFEST_DIR"));
    let mut scene = squama::scene::Scene::load(path.as_ref()).unwrap();
    scene.solver.face_ends = ends;
    let model = squama::model::Model::compile(&scene).unwrap();
    let mut sim = squama::sim::Simulation::new(&model);
    let dt = model.solver.dt_max_s;
    // Set-up: drive into the second regime, where every contact the run will see exists.
    while sim.depth() < 6.0 {
        sim.step(dt).unwrap();
    }
    let count = |sim: &mut squama::sim::Simulation, rapier_only: bool| {
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        for _ in 0..2_000 {
            if rapier_only {
                sim.step_engine_only(dt);
            } else {
                sim.step(dt).unwrap();
            }
        }
        ALLOCATIONS.load(Ordering::SeqCst) - before
    };
    let full = count(&mut sim, false);
    let rapier = count(&mut sim, true);
    let full_again = count(&mut sim, false);
    eprintln!(
        "{ends:?}: allocations in 2,000 steps: full {full}, {full_again}; rapier alone {rapier}"
    );
    assert!(
        full <= rapier && full_again <= rapier,
        "{ends:?}: squama's step work allocates"
    );
}
