//! A short rerun recording, read back with rerun's own decoder (feature `rerun`).
#![cfg(feature = "rerun")]

use std::collections::{BTreeMap, BTreeSet};

use rerun::external::re_log_encoding::DecoderApp;
use rerun::external::re_log_types::LogMsg;
use rerun::log::Chunk;

#[test]
fn recording_holds_the_documented_entities_time_lines_and_frames() {
    let path = format!("{}/scenes/config-3.toml", env!("CARGO_MANIFEST_DIR"));
    let mut scene = squama::scene::Scene::load(path.as_ref()).unwrap();
    scene.indenter.depth_mm = 2.5;
    let model = squama::model::Model::compile(&scene).unwrap();
    let dir = std::env::temp_dir().join(format!("squama-rerun-{}", std::process::id()));
    let file = dir.join("short.rrd");
    let every = 200;
    let mut rec = squama::recording::Recorder::create(&file, &model, every).unwrap();
    let out = squama::run::run_observed(&model, &mut |_| {}, &mut |sim| rec.observe(sim)).unwrap();
    let frames = rec.finish().unwrap();
    assert_eq!(frames, out.summary.steps / every);

    // Rows per entity, and the time lines seen.
    let mut rows: BTreeMap<String, usize> = BTreeMap::new();
    let mut timelines: BTreeSet<String> = BTreeSet::new();
    let reader = std::io::BufReader::new(std::fs::File::open(&file).unwrap());
    for msg in DecoderApp::decode_lazy(reader) {
        if let LogMsg::ArrowMsg(_, arrow) = msg.expect("a valid message") {
            let chunk = Chunk::from_arrow_msg(&arrow).expect("a valid chunk");
            if chunk.is_static() {
                continue;
            }
            *rows.entry(chunk.entity_path().to_string()).or_default() += chunk.num_rows();
            timelines.extend(chunk.timelines().keys().map(|t| t.to_string()));
        }
    }
    assert!(
        timelines.contains("step") && timelines.contains("depth_um"),
        "{timelines:?}"
    );
    let n = model.scales.as_ref().unwrap().exits.len();
    let mut expected = vec![
        "/scene/scales".to_string(),
        "/scene/indenter".to_string(),
        "/scene/anchors".to_string(),
        "/scene/foundation/surface".to_string(),
        "/scene/foundation/pressure".to_string(),
        "/scene/contacts/indenter".to_string(),
        "/scene/contacts/scales".to_string(),
        "/plots/force/simulated".to_string(),
        "/plots/force/closed_form".to_string(),
    ];
    expected.extend((0..n).map(|i| format!("/plots/rotation/scale_{i}")));
    for e in &expected {
        assert_eq!(rows.get(e).copied(), Some(frames as usize), "{e}: {rows:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
