//! Ranks of 4-face sets. A set is `[a, b, c, d]` with `a < b < c < d`; its rank is its position in
//! lexicographic order among all C(n, 4) sets. Ranks are u64: C(n, 4) exceeds u32 past 568 faces.
//! The GPU kernels use the same arithmetic (`screen/shader/combin.wgsl`).

/// Binomial coefficient C(n, k) for k ≤ 4, exact in u64 for every n this crate accepts (n < 2^16).
pub fn binomial(n: u64, k: u32) -> u64 {
    match k {
        0 => 1,
        1 => n,
        2 => n * n.saturating_sub(1) / 2,
        3 => {
            if n < 3 {
                0
            } else {
                n * (n - 1) / 2 * (n - 2) / 3
            }
        }
        4 => {
            if n < 4 {
                0
            } else {
                n * (n - 1) / 2 * (n - 2) / 3 * (n - 3) / 4
            }
        }
        _ => unreachable!("only k <= 4 is used"),
    }
}

/// Number of 4-face sets of `n` faces.
pub fn set_count(n: usize) -> u64 {
    binomial(n as u64, 4)
}

/// Lexicographic rank of a sorted set. Computed through the complement map e -> n-1-e, under which
/// lexicographic order becomes reversed co-lexicographic order (whose rank is a plain sum of binomials).
pub fn rank_set(n: usize, set: [usize; 4]) -> u64 {
    let n64 = n as u64;
    let m = |e: usize| n64 - 1 - e as u64;
    let colex = binomial(m(set[3]), 1) + binomial(m(set[2]), 2) + binomial(m(set[1]), 3) + binomial(m(set[0]), 4);
    set_count(n) - 1 - colex
}

/// Inverse of [`rank_set`].
pub fn unrank_set(n: usize, rank: u64) -> [usize; 4] {
    let mut r = set_count(n) - 1 - rank;
    let mut out = [0usize; 4];
    let mut hi = n as u64; // exclusive upper bound for the next colex element
    for (slot, k) in [(0usize, 4u32), (1, 3), (2, 2), (3, 1)] {
        // largest x < hi with C(x, k) <= r
        let x = largest_below(hi, k, r);
        r -= binomial(x, k);
        hi = x;
        out[slot] = n - 1 - x as usize;
    }
    out
}

/// Largest x in [k-1, hi) with C(x, k) <= r, by binary search (C(x, k) is increasing in x there).
fn largest_below(hi: u64, k: u32, r: u64) -> u64 {
    let (mut lo, mut hi) = (k as u64 - 1, hi - 1);
    while lo < hi {
        let mid = lo + (hi - lo).div_ceil(2);
        if binomial(mid, k) <= r {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    lo
}

/// Advances a sorted set to its lexicographic successor; false after the last one.
pub fn next_set(n: usize, set: &mut [usize; 4]) -> bool {
    for i in (0..4).rev() {
        if set[i] < n - 4 + i {
            set[i] += 1;
            for j in i + 1..4 {
                set[j] = set[j - 1] + 1;
            }
            return true;
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn ranks_follow_lexicographic_enumeration() {
        for n in 4..12 {
            let mut set = [0, 1, 2, 3];
            let mut rank = 0u64;
            loop {
                assert_eq!(rank_set(n, set), rank, "n={n} set={set:?}");
                assert_eq!(unrank_set(n, rank), set);
                rank += 1;
                if !next_set(n, &mut set) {
                    break;
                }
            }
            assert_eq!(rank, set_count(n));
        }
    }

    #[test]
    fn counts_match_table_one() {
        assert_eq!(set_count(13), 715);
        assert_eq!(set_count(24), 10_626);
        assert_eq!(set_count(32), 35_960);
        assert!(set_count(569) > u32::MAX as u64);
        assert_eq!(set_count(1280), 111_324_569_280);
    }

    proptest! {
        #[test]
        fn unrank_inverts_rank(n in 4usize..20_000, frac in 0.0f64..1.0) {
            let total = set_count(n);
            let rank = ((total - 1) as f64 * frac) as u64;
            let set = unrank_set(n, rank);
            prop_assert!(set[0] < set[1] && set[1] < set[2] && set[2] < set[3] && set[3] < n);
            prop_assert_eq!(rank_set(n, set), rank);
        }
    }
}
