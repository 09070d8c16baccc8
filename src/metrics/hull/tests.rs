//! The hull's own tests: a square's hull, ridge keys against the insertion sort they replaced, determinant signs.
use super::*;

#[test]
fn unit_square_has_four_edges_and_area_one() {
    let pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5], [0.5, 0.0]];
    let f = convex_hull(&pts).unwrap();
    assert!((volume(&pts, &f) - 1.0).abs() < 1e-12);
    assert_eq!(f.len(), 4);
    for facet in &f {
        assert!(facet.offset.abs() < 1e-12 || (facet.offset - 1.0).abs() < 1e-12);
    }
}

/// The ridge name as it was built per ridge (insertion sort of the D−2 other vertices): the
/// reference for `ridge_keys`, which sorts once per facet.
fn ridge_key_by_insertion<const D: usize>(v: &[usize; D], j: usize, k: usize) -> u128 {
    let mut key = [u32::MAX; 4];
    let mut n = 0;
    for (q, &x) in v.iter().enumerate() {
        if q != j && q != k {
            let mut i = n;
            while i > 0 && key[i - 1] > x as u32 {
                key[i] = key[i - 1];
                i -= 1;
            }
            key[i] = x as u32;
            n += 1;
        }
    }
    key.iter().fold(0u128, |acc, &x| (acc << 32) | x as u128)
}

fn assert_ridge_keys<const D: usize>(v: [usize; D]) {
    for j in 0..D {
        let keys: Vec<(usize, u128)> = ridge_keys(&v, j).collect();
        let reference: Vec<(usize, u128)> = (0..D)
            .filter(|&k| k != j)
            .map(|k| (k, ridge_key_by_insertion(&v, j, k)))
            .collect();
        assert_eq!(keys, reference, "{v:?}, apex slot {j}");
    }
}

#[test]
fn ridge_keys_name_each_ridge_as_the_insertion_sort_did() {
    let mut state = 7u64;
    for _ in 0..2000 {
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as usize % 1000
        };
        let mut v6 = [0usize; 6];
        for q in 0..6 {
            // distinct vertices, in any order
            v6[q] = loop {
                let x = next();
                if !v6[..q].contains(&x) {
                    break x;
                }
            };
        }
        assert_ridge_keys(v6);
        assert_ridge_keys([v6[0], v6[1], v6[2]]);
        assert_ridge_keys([v6[0], v6[1], v6[2], v6[3], v6[4]]);
    }
}

#[test]
fn determinant_of_a_permutation_has_its_sign() {
    assert_eq!(det([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 2.0]]), -2.0);
}
