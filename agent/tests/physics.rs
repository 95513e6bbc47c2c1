//! The explorer on the physics world, with a tiny budget (run in release mode).

use afford_agent::acquisition::StrategySpec;
use afford_agent::{Explorer, ExplorerConfig, ValidExplorerConfig};

fn config() -> ValidExplorerConfig {
    let mut config = ExplorerConfig::new(StrategySpec::Ucb { kappa: 2.0 });
    config.trials = 8;
    config.seed = 11;
    config.refit.first = 3;
    config.validate().unwrap()
}

#[test]
fn physics_trials_record_full_descriptors_and_resume_exactly() {
    let mut whole = Explorer::builder(config()).build().unwrap();
    while !whole.is_done() {
        whole.step().unwrap();
    }
    assert_eq!(whole.fits().len(), 2, "fits at 3 and 6 points");
    for r in whole.trials() {
        assert!(r.candidates > 0 && r.strategy == "ucb");
        if let Some(x) = &r.descriptor {
            assert_eq!(x.len(), afford_learner::features::NUM_FEATURES);
        }
        assert!((0.0..=1.0).contains(&r.mean) && r.var > 0.0);
    }
    assert!(
        whole.trials()[5].active_features < 151,
        "fitted before trial 5"
    );

    let mut resumed = Explorer::builder(config())
        .resume_from(whole.trials()[..5].to_vec())
        .build()
        .unwrap();
    while !resumed.is_done() {
        resumed.step().unwrap();
    }
    assert_eq!(resumed.trials(), whole.trials());
    assert_eq!(
        resumed.model().as_smoothed_beta().unwrap().weights(),
        whole.model().as_smoothed_beta().unwrap().weights()
    );
}

#[test]
fn explorers_can_run_on_worker_threads() {
    fn assert_send<T: Send>() {}
    assert_send::<Explorer>();
    let handle = std::thread::spawn(|| {
        let mut explorer = Explorer::builder(config()).build().unwrap();
        explorer.step().unwrap().trial
    });
    assert_eq!(handle.join().unwrap(), 0);
}
