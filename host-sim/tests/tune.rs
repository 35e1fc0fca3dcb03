//! `dsa-sim tune` on the default robot with the lumped wing: the nominal 22 Hz / 68° gives μ, r3 whose own
//! simulation is within 0.3 Hz / 2°, with a positive Hopf margin; 60 Hz is reported
//! unreachable with the nearest reachable point. Runs of 1.5 s, last 0.75 s analysed, to
//! keep the test short (the CLI uses the scenario's 2 s / 1 s; `dsa-sim tune
//! --frequency-hz 22 --amplitude-deg 68` gives μ = 137.6, r3 = 61.7 in 4 runs and
//! 20 Hz / 60° μ = 104.8, r3 = 46.1 in 5).

use dsa_sim::config::params::KEY;
use dsa_sim::config::scenario::Scenario;
use dsa_sim::sim::simulate;
use dsa_sim::studies::tune::tune;

fn robot() -> Scenario {
    let mut s = Scenario::defaults();
    s.edit(|p| {
        // The lumped wing: the numbers above were measured on it.
        p.wing.model = dsa_sim::config::params::WingModel::Lumped;
        p.sim.duration_s = 1.5;
        p.sim.analysis_window_s = 0.75;
    })
    .unwrap();
    s
}

#[test]
fn tune_reaches_the_nominal_point_and_refuses_60_hz() {
    let base = robot();
    let r = tune(&base, 22.0, 68.0).unwrap();
    assert!(r.reachable, "{r:?}");
    let mut s = base.clone();
    s.edit(|p| {
        p.dsa.mu = r.mu;
        p.dsa.r3_per_s = r.r3_per_s;
    })
    .unwrap();
    let sm = simulate(&s).unwrap().summary;
    let f = sm.frequency_hz.unwrap();
    assert!((f - 22.0).abs() <= 0.3, "{f}");
    assert!(
        (sm.amplitude_deg - 68.0).abs() <= 2.0,
        "{}",
        sm.amplitude_deg
    );
    assert!(r.hopf_margin.unwrap() > 0.0);
    assert!((0.0..=1.0).contains(&r.duty_headroom));
    let json = serde_json::to_value(&r).unwrap();
    for k in [KEY.dsa.mu, KEY.dsa.r3_per_s, KEY.dsa.kappa] {
        assert!(json[k].is_number(), "{k}");
    }

    let r = tune(&base, 60.0, 60.0).unwrap();
    assert!(!r.reachable);
    assert!(r.message.contains("unreachable"), "{}", r.message);
}
