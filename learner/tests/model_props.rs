//! Property tests of the posterior's invariants.

use afford_learner::{Dataset, Prior, SmoothedBeta, loo_loss};
use proptest::prelude::*;

fn arb_model() -> impl Strategy<Value = (Dataset, Vec<f64>, Prior)> {
    (1usize..4, 1usize..14).prop_flat_map(|(d, n)| {
        (
            prop::collection::vec(-3.0..3.0f64, n * d),
            prop::collection::vec((0.0..3.0f64, 0.0..3.0f64), n),
            prop::collection::vec(prop_oneof![Just(0.0), 0.0..4.0f64], d),
            (0.1..5.0f64, 0.1..5.0f64),
        )
            .prop_map(move |(x, counts, w, (a, b))| {
                let (successes, failures) = counts.into_iter().unzip();
                let data = Dataset::from_parts(d, x, successes, failures).unwrap();
                (data, w, Prior::new(a, b).unwrap())
            })
    })
}

proptest! {
    #[test]
    fn posterior_invariants((data, w, prior) in arb_model(), q in prop::collection::vec(-4.0..4.0f64, 3)) {
        let d = data.d;
        let model = SmoothedBeta::new(data, w, prior, None).unwrap();
        let p = model.posterior(&q[..d]);
        prop_assert!(p.mean() > 0.0 && p.mean() < 1.0);
        prop_assert!(p.alpha >= prior.alpha && p.beta >= prior.beta);
    }

    #[test]
    fn a_new_success_never_lowers_the_mean_there((data, w, prior) in arb_model(), q in prop::collection::vec(-4.0..4.0f64, 3)) {
        let d = data.d;
        let mut model = SmoothedBeta::new(data, w, prior, None).unwrap();
        let before = model.posterior(&q[..d]).mean();
        model.add(&q[..d], 1.0, 0.0).unwrap();
        prop_assert!(model.posterior(&q[..d]).mean() >= before);
    }

    #[test]
    fn permuting_rows_changes_nothing((data, w, prior) in arb_model(), seed in any::<u64>(), q in prop::collection::vec(-4.0..4.0f64, 3)) {
        let n = data.n();
        let mut order: Vec<usize> = (0..n).collect();
        // Fisher-Yates with a splitmix sequence from the seed.
        let mut s = seed;
        for i in (1..n).rev() {
            s = s.wrapping_add(0x9E3779B97F4A7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
            order.swap(i, ((z ^ (z >> 31)) % (i as u64 + 1)) as usize);
        }
        let mut shuffled = Dataset::new(data.d);
        for &i in &order {
            shuffled.push(data.row(i), data.successes[i], data.failures[i]).unwrap();
        }
        let a = SmoothedBeta::new(data.clone(), w.clone(), prior, None).unwrap().posterior(&q[..data.d]);
        let b = SmoothedBeta::new(shuffled.clone(), w.clone(), prior, None).unwrap().posterior(&q[..data.d]);
        prop_assert!((a.alpha - b.alpha).abs() <= 1e-12 * a.alpha);
        prop_assert!((a.beta - b.beta).abs() <= 1e-12 * a.beta);
        let la = loo_loss(&data, &w, prior).unwrap();
        let lb = loo_loss(&shuffled, &w, prior).unwrap();
        prop_assert!((la - lb).abs() <= 1e-12 * la.max(1e-12));
    }
}
