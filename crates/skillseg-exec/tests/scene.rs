//! Finding a demonstration's scene in the manifest beside it.

use skillseg_exec::{SceneError, scene_of};
use skillseg_sim::{Manifest, SceneLookupError, SimParams, simulate_stamping};

#[test]
fn the_scene_comes_from_the_manifest_entry_of_the_file() {
    let params = SimParams::default();
    let demo = simulate_stamping(&params, 1, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let manifest = Manifest::new(&params, std::slice::from_ref(&demo), |d| {
        format!("{}.csv", d.name)
    });
    skillseg_io::write_json(dir.path().join("manifest.json"), &manifest).unwrap();

    let (scene, setup) = scene_of(&dir.path().join("user1-stamping.csv")).unwrap();
    assert_eq!(Some(&scene), demo.scene.as_ref());
    assert_eq!(setup, demo.setup);

    let other = dir.path().join("user2-stamping.csv");
    match scene_of(&other) {
        Err(SceneError::Lookup { source, .. }) => {
            assert_eq!(
                source,
                SceneLookupError::NoEntry("user2-stamping.csv".into())
            )
        }
        other => panic!("expected a missing entry, got {other:?}"),
    }
}

#[test]
fn a_demonstration_without_a_manifest_names_the_file_and_the_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let demo = dir.path().join("recorded.csv");
    let error = scene_of(&demo).unwrap_err();
    assert!(matches!(error, SceneError::Manifest { .. }), "{error:?}");
    let message = error.to_string();
    assert!(message.contains("recorded.csv"), "{message}");
    assert!(message.contains("manifest.json"), "{message}");
}
