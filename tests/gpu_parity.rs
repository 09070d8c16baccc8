//! Every backend returns the survivors of the plain f64 criterion, set for set. The GPU backend runs
//! wherever wgpu finds an adapter (software ones included); without any adapter its tests print why
//! they skipped.

mod common;
#[cfg(feature = "gpu")]
use common::gpu;
use common::{backends, Lcg};

use quadgrasp::combin::{next_set, set_count};
use quadgrasp::core::Friction;
use quadgrasp::geom::Vec3;
use quadgrasp::mesh::load_mesh;
use quadgrasp::orientation::passes_delta;
use quadgrasp::screen::cpu::hull::{class_of, classify_set, to_f32, CLASS_FAIL, CLASS_PASS};
use quadgrasp::screen::cpu::CpuScreen;
use quadgrasp::screen::{collect_survivors, pick_backend, BackendChoice, FaceSet, OrientationScreen};
use std::ops::ControlFlow;
use std::sync::{Arc, Mutex};

#[cfg(feature = "gpu")]
use quadgrasp::screen::gpu::{GpuConfig, GpuContext, GpuScreen};

/// Inward unit normals of a bundled icosphere, one face per triangle, read by the library's loader.
fn mesh(name: &str) -> Vec<Vec3> {
    load_mesh(&common::mesh_path(&format!("{name}.obj")))
        .unwrap()
        .triangle_normals()
}

/// Survivors by the definition: every set, decided by `passes_delta` alone.
fn reference(normals: &[Vec3], fr: &Friction) -> Vec<FaceSet> {
    let n = normals.len();
    let mut set = [0, 1, 2, 3];
    let mut out = Vec::new();
    loop {
        if passes_delta(&set.map(|i| normals[i]), fr) {
            out.push(set.map(|i| i as u32));
        }
        if !next_set(n, &mut set) {
            return out;
        }
    }
}

/// Normals whose sets sit on the boundary δ = sin α (rings at heights sin α ± 1e-7 .. 3e-8 about a
/// tilted axis), plus coplanar normals through the origin, duplicates and antipodes.
fn adversarial(fr: &Friction) -> Vec<Vec3> {
    let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
    let e1 = axis.cross(&Vec3::x()).normalize();
    let e2 = axis.cross(&e1);
    let ring = |h: f64, phase: f64, k: usize| -> Vec<Vec3> {
        let r = (1.0 - h * h).sqrt();
        (0..k)
            .map(|i| {
                let t = phase + std::f64::consts::TAU * i as f64 / k as f64;
                (e1 * (r * t.cos()) + e2 * (r * t.sin()) + axis * h).normalize()
            })
            .collect()
    };
    let s = fr.sin_alpha;
    let mut n = Vec::new();
    n.extend(ring(s - 1e-7, 0.0, 3));
    n.extend(ring(s + 1e-7, 0.4, 3));
    n.extend(ring(s, 1.1, 3));
    n.extend(ring(s + 3e-8, 2.0, 2));
    n.extend(ring(0.0, 0.2, 4)); // coplanar through the origin
    n.push(n[0]); // duplicates
    n.push(n[9]);
    n.push(-n[4]); // antipodes
    n.push(-axis);
    n
}

fn random_normals(seed: u64, count: usize) -> Vec<Vec3> {
    let mut g = Lcg(seed);
    (0..count).map(|_| g.unit()).collect()
}

fn assert_parity(normals: &[Vec3], fr: &Friction, what: &str) {
    let expected = reference(normals, fr);
    for mut b in backends() {
        let (got, stats) = collect_survivors(b.as_mut(), normals, fr).unwrap();
        assert_eq!(
            got.len(),
            expected.len(),
            "{what}: {} found {} survivors, expected {}",
            b.name(),
            got.len(),
            expected.len()
        );
        assert!(got == expected, "{what}: {} survivors differ", b.name());
        assert_eq!(stats.examined, set_count(normals.len()));
        assert_eq!(stats.survivors, expected.len() as u64);
        assert!(stats.rechecked >= stats.survivors);
    }
}

#[test]
fn icosphere_1_survivors_are_identical_on_every_backend() {
    let fr = Friction::new(0.36).unwrap();
    assert_parity(&mesh("icosphere_1"), &fr, "icosphere_1");
}

#[test]
fn random_normal_sets_are_identical_on_every_backend() {
    for (seed, mu) in [(1u64, 0.36), (2, 0.1), (3, 0.9), (4, 0.02)] {
        let fr = Friction::new(mu).unwrap();
        assert_parity(&random_normals(seed, 30), &fr, &format!("random seed {seed} mu {mu}"));
    }
}

#[test]
fn near_boundary_coplanar_and_duplicate_normals_are_identical_on_every_backend() {
    for mu in [0.36, 0.5] {
        let fr = Friction::new(mu).unwrap();
        let n = adversarial(&fr);
        assert_parity(&n, &fr, &format!("adversarial mu {mu}"));
    }
}

#[test]
fn cpu_twin_never_fails_a_passing_set() {
    let fr = Friction::new(0.36).unwrap();
    let n = adversarial(&fr);
    let n32 = to_f32(&n);
    let mut set = [0, 1, 2, 3];
    let (mut uncertain, mut total) = (0, 0);
    loop {
        let word = classify_set(&set.map(|i| n32[i]), fr.sin_alpha as f32);
        let pass = passes_delta(&set.map(|i| n[i]), &fr);
        assert!(
            !(class_of(word) == CLASS_FAIL && pass),
            "{set:?} certified failing but passes"
        );
        assert!(
            class_of(word) != CLASS_PASS || pass,
            "{set:?} certified passing but fails"
        );
        uncertain += (class_of(word) > CLASS_PASS) as u32;
        total += 1;
        if !next_set(n.len(), &mut set) {
            break;
        }
    }
    // the construction does put sets within the margin of the boundary
    assert!(uncertain > 0 && uncertain < total, "{uncertain} uncertain of {total}");
}

#[test]
fn a_sink_can_stop_every_backend_and_progress_reaches_the_stop() {
    let fr = Friction::new(0.36).unwrap();
    let n = random_normals(9, 140); // 15.6M sets: several chunks
    let total = set_count(n.len());
    for mut b in backends() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let log = seen.clone();
        b.set_progress(Box::new(move |done, all| log.lock().unwrap().push((done, all))));
        let mut chunks = 0;
        let mut last: Option<FaceSet> = None;
        let stats = b
            .screen(&n, &fr, &mut |chunk: &[FaceSet]| {
                for s in chunk {
                    assert!(last.is_none_or(|l| l < *s), "not ascending");
                    last = Some(*s);
                }
                chunks += 1;
                if chunks == 2 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .unwrap();
        assert_eq!(chunks, 2, "{}", b.name());
        assert!(stats.examined < total, "{} did not stop", b.name());
        let seen = seen.lock().unwrap();
        assert_eq!(seen.len(), 2);
        assert_eq!(*seen.last().unwrap(), (stats.examined, total));
    }
}

#[test]
fn backend_choice_parses_and_picks() {
    assert_eq!("auto".parse::<BackendChoice>(), Ok(BackendChoice::Auto));
    assert_eq!("cpu".parse::<BackendChoice>(), Ok(BackendChoice::Cpu));
    assert_eq!("gpu".parse::<BackendChoice>(), Ok(BackendChoice::Gpu));
    assert!("cuda".parse::<BackendChoice>().is_err());
    assert_eq!(pick_backend(BackendChoice::Cpu).unwrap().name(), "cpu");
    // auto never fails; it names a GPU only when a hardware adapter exists
    let auto = pick_backend(BackendChoice::Auto).unwrap().name();
    assert!(auto == "cpu" || auto.starts_with("gpu ("), "{auto}");
    #[cfg(feature = "gpu")]
    match (pick_backend(BackendChoice::Gpu), gpu()) {
        (Ok(s), Some(_)) => assert!(s.name().starts_with("gpu (")),
        (Err(e), None) => assert!(e.to_string().contains("no GPU adapter"), "{e}"),
        (r, ctx) => panic!(
            "gpu backend {:?} but adapter present: {}",
            r.map(|s| s.name()),
            ctx.is_some()
        ),
    }
    #[cfg(not(feature = "gpu"))]
    assert!(pick_backend(BackendChoice::Gpu).is_err());
}

#[cfg(feature = "gpu")]
mod device {
    use super::*;
    use quadgrasp::combin::{rank_set, unrank_set};

    fn ctx_or_skip(test: &str) -> Option<Arc<GpuContext>> {
        let ctx = gpu();
        if ctx.is_none() {
            eprintln!("{test}: skipped, no GPU adapter at all");
        }
        ctx
    }

    #[test]
    fn gpu_ranks_match_combin_near_2_pow_32_and_the_last_rank() {
        let Some(ctx) = ctx_or_skip("ranks") else { return };
        let screen = GpuScreen::new(&ctx).unwrap();
        let cases: [(usize, u64, u32); 5] = [
            (10, 0, 210),
            (600, (1u64 << 32) - 300, 600),
            (1280, (1u64 << 32) - 300, 600),
            (1280, set_count(1280) - 500, 500),
            (16383, set_count(16383) - 70, 70),
        ];
        for (n, start, count) in cases {
            let got = screen.unrank_check(n, start, count).unwrap();
            for (i, (set, rank, succ)) in got.iter().enumerate() {
                let r = start + i as u64;
                let want = unrank_set(n, r);
                assert_eq!(set.map(|x| x as usize), want, "n={n} rank={r}");
                assert_eq!(*rank, rank_set(n, want), "n={n} rank={r}");
                let mut next = want;
                if next_set(n, &mut next) {
                    assert_eq!(
                        [succ[0] as usize, succ[1] as usize],
                        [next[0], next[3]],
                        "successor n={n} rank={r}"
                    );
                }
            }
        }
    }

    #[test]
    fn wgsl_classification_matches_the_cpu_twin_set_by_set() {
        let Some(ctx) = ctx_or_skip("twin") else { return };
        let mut screen = GpuScreen::new(&ctx).unwrap();
        for (what, n, fr) in [
            ("icosphere_1", mesh("icosphere_1"), Friction::new(0.36).unwrap()),
            (
                "adversarial",
                adversarial(&Friction::new(0.36).unwrap()),
                Friction::new(0.36).unwrap(),
            ),
            ("random", random_normals(5, 40), Friction::new(0.2).unwrap()),
        ] {
            let n32 = to_f32(&n);
            let mut gpu_words = std::collections::HashMap::new();
            screen
                .raw_survivors(&n, &fr, 0, u64::MAX, &mut |_, raw| {
                    for r in raw {
                        gpu_words.insert(r.set, r.word);
                    }
                    ControlFlow::Continue(())
                })
                .unwrap();
            let (mut differ, mut total) = (0u64, 0u64);
            let mut set = [0usize, 1, 2, 3];
            loop {
                let key = set.map(|i| i as u32);
                let twin = classify_set(&set.map(|i| n32[i]), fr.sin_alpha as f32);
                // the kernel drops fails, hint and all
                let gpu = gpu_words.get(&key).copied().unwrap_or(CLASS_FAIL);
                let twin = if class_of(twin) == CLASS_FAIL { CLASS_FAIL } else { twin };
                if gpu != twin {
                    if differ < 8 {
                        eprintln!("{what} {set:?}: gpu {gpu:#x} twin {twin:#x}");
                    }
                    differ += 1;
                    assert!(
                        !(class_of(gpu) == CLASS_FAIL && class_of(twin) == CLASS_PASS),
                        "{what} {set:?}: GPU fails a certain pass"
                    );
                }
                if class_of(gpu) == CLASS_FAIL {
                    assert!(
                        !passes_delta(&set.map(|i| n[i]), &fr),
                        "{what} {set:?}: GPU fails a passing set"
                    );
                }
                total += 1;
                if !next_set(n.len(), &mut set) {
                    break;
                }
            }
            eprintln!("{what}: {differ} of {total} classification words differ between WGSL and the CPU twin");
            assert!(differ * 1000 <= total, "{what}: {differ} of {total} differ");
        }
    }

    #[test]
    fn overflow_grows_the_buffer_or_splits_the_chunk_and_loses_nothing() {
        let Some(ctx) = ctx_or_skip("overflow") else { return };
        let fr = Friction::new(0.36).unwrap();
        let n: Vec<Vec3> = mesh("icosphere_1").into_iter().take(40).collect();
        let expected = reference(&n, &fr);
        for config in [
            GpuConfig {
                chunk_sets: 5000,
                capacity: 16,
                max_capacity: 1 << 20,
            }, // grows
            GpuConfig {
                chunk_sets: 5000,
                capacity: 16,
                max_capacity: 64,
            }, // splits
        ] {
            let mut screen = GpuScreen::with_config(&ctx, config).unwrap();
            let (got, _) = collect_survivors(&mut screen, &n, &fr).unwrap();
            assert!(screen.retries() > 0, "{config:?} never overflowed");
            assert!(
                got == expected,
                "{config:?}: {} survivors, expected {}",
                got.len(),
                expected.len()
            );
        }
    }

    /// 4.3·10⁸ sets: minutes on a software adapter, so run on demand (`--ignored`).
    #[test]
    #[ignore]
    fn icosphere_2_counts_agree_between_cpu_and_gpu() {
        let Some(ctx) = ctx_or_skip("icosphere_2") else { return };
        let fr = Friction::new(0.36).unwrap();
        let n = mesh("icosphere_2");
        let count = |s: &mut dyn OrientationScreen| {
            let mut sum = 0u64;
            let stats = s.screen(&n, &fr, &mut |c: &[FaceSet]| {
                sum += c.len() as u64;
                ControlFlow::Continue(())
            });
            (sum, stats.unwrap())
        };
        let cpu = count(&mut CpuScreen::new());
        let gpu = count(&mut GpuScreen::new(&ctx).unwrap());
        assert_eq!(cpu, gpu);
        assert_eq!(cpu.1.examined, set_count(320));
    }
}
