//! `--shard I/N`: the shards of a batch partition it, and together give the unsharded output.

use std::path::Path;
use std::process::Command;

fn run(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_quadgrasp"))
        .args(args)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The lines of a JSONL file without their timings (which differ between runs), sorted.
fn lines(path: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("timings_ms");
            v.to_string()
        })
        .collect();
    v.sort();
    v
}

#[test]
fn shards_union_equals_the_whole_batch() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = dir.path().join("meshes");
    std::fs::create_dir(&meshes).unwrap();
    for name in [
        "tetrahedron.obj",
        "cube.obj",
        "octahedron.obj",
        "triangular_prism.obj",
        "l_bracket.off",
    ] {
        std::fs::copy(Path::new("examples/meshes").join(name), meshes.join(name)).unwrap();
    }
    std::fs::write(meshes.join("broken.obj"), "v 0 0 0\nf 1 1 1\n").unwrap();
    let d = meshes.to_str().unwrap();
    for command in ["screen", "plan"] {
        let whole = dir.path().join(format!("{command}.jsonl"));
        run(&[command, d, "--jsonl", whole.to_str().unwrap(), "--backend", "cpu"]);
        let mut union = Vec::new();
        for i in 0..3 {
            let part = dir.path().join(format!("{command}{i}.jsonl"));
            let shard = format!("{i}/3");
            run(&[
                command,
                d,
                "--jsonl",
                part.to_str().unwrap(),
                "--backend",
                "cpu",
                "--shard",
                &shard,
            ]);
            union.extend(lines(&part));
        }
        union.sort();
        assert_eq!(lines(&whole).len(), 6);
        assert_eq!(union, lines(&whole), "{command}");
    }
}
