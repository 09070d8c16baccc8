//! The ε_L1 bound that lets the contact search skip hulls (`metrics::bound`): the value it returns is
//! ε_L1's own (to rounding), it is tight at the contacts its facets came from, it never claims
//! ε ≤ t when ε > t, and its least value is where that answer turns.

mod common;
use common::Lcg;

use quadgrasp::core::WrenchFrame;
use quadgrasp::geom::Vec3;
use quadgrasp::metrics::*;

/// Four contacts on the unit sphere with inward normals: a grasp that is often, not always, closure.
fn grasp(rng: &mut Lcg) -> Vec<ContactPoint> {
    (0..4)
        .map(|_| {
            let p = rng.unit();
            ContactPoint::world(p, -p)
        })
        .collect()
}

#[test]
fn the_bound_is_epsilon_l1s_value_tight_at_home_and_never_below_the_exact_value() {
    let frame = WrenchFrame {
        center_of_mass: Vec3::zeros(),
        torque_scale: 1.0,
    };
    let mut rng = Lcg(7);
    let (mut closure, mut rejected, mut kept) = (0, 0, 0);
    for _ in 0..400 {
        let mu = 0.2 + 0.6 * rng.next();
        let x = grasp(&mut rng);
        let (e, facets) = epsilon_l1_with_facets(&x, mu, 4, &frame, 24);
        let exact = epsilon_l1(&x, mu, 4, &frame);
        // the same nearest facet, possibly reached by another path through a larger part of the hull
        assert!(
            (e.is_nan() && exact.is_nan()) || (e - exact).abs() <= 1e-12 * exact.abs(),
            "{e} != {exact}"
        );
        if e.is_nan() || e <= 0.0 {
            continue;
        }
        closure += 1;
        assert!(epsilon_l1_at_most(&x, mu, 4, &frame, &facets, e * (1.0 + 1e-9)));
        // moved contacts, from small to large moves, asked about thresholds around the old ε
        for scale in [1e-3, 1e-2, 1e-1] {
            let y: Vec<ContactPoint> = x
                .iter()
                .map(|c| ContactPoint {
                    point: c.point + Vec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5) * (2.0 * scale),
                    ..*c
                })
                .collect();
            let ey = epsilon_l1(&y, mu, 4, &frame);
            // the least bound is the threshold where the answer turns, and never below ε
            let bound = epsilon_l1_bound(&y, mu, 4, &frame, &facets);
            assert!(ey.is_nan() || ey <= bound + 1e-12, "bound {bound}, exact {ey}");
            assert!(epsilon_l1_at_most(&y, mu, 4, &frame, &facets, bound));
            assert!(bound == 0.0 || !epsilon_l1_at_most(&y, mu, 4, &frame, &facets, bound * (1.0 - 1e-12)));
            for t in [0.9 * e, e, 1.1 * e] {
                if epsilon_l1_at_most(&y, mu, 4, &frame, &facets, t) {
                    rejected += 1;
                    assert!(ey.is_nan() || ey <= t + 1e-12, "bound says ≤ {t}, exact {ey}");
                } else {
                    kept += 1;
                }
            }
        }
    }
    // the test exercises both answers
    assert!(
        closure > 50 && rejected > 100 && kept > 100,
        "{closure} {rejected} {kept}"
    );
}
