//! The first few of a total order without sorting the rest.

use std::cmp::Ordering;

/// Keeps the `k` first elements of `v` under `cmp` (a total order), sorted: linear-time selection,
/// then a sort of those alone (one scan when `k` is 1). The result is the head of `v` sorted.
pub(crate) fn keep_first<T: Copy>(v: &mut Vec<T>, k: usize, cmp: impl Fn(&T, &T) -> Ordering) {
    if k == 1 {
        let first = v.iter().copied().min_by(&cmp);
        v.clear();
        v.extend(first);
        return;
    }
    if k < v.len() {
        v.select_nth_unstable_by(k, &cmp);
        v.truncate(k);
    }
    v.sort_unstable_by(&cmp);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kept_elements_are_the_head_of_the_sorted_order() {
        let v: Vec<(u32, u32)> = (0..200u32).map(|i| ((i * 37) % 23, i)).collect();
        let mut sorted = v.clone();
        sorted.sort();
        for k in [0, 1, 2, 7, 199, 200, 500] {
            let mut kept = v.clone();
            keep_first(&mut kept, k, |a, b| a.cmp(b));
            assert_eq!(kept, sorted[..k.min(200)], "k = {k}");
        }
    }
}
