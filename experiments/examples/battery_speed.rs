use afford_experiments::compare_config::CompareConfig;
fn main() {
    let mut c = CompareConfig::default();
    let args: Vec<u64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    c.battery.poses = args[0]; c.battery.candidates_per_scene = args[1]; c.battery.truth_samples = args[2];
    let spec = c.battery_spec();
    let (k, m) = spec.key().unwrap();
    let t = std::time::Instant::now();
    let b = spec.build(&k, &m, &indicatif::ProgressBar::hidden()).unwrap();
    let s = b.summary();
    println!("{:.1}s {:?}", t.elapsed().as_secs_f64(), s);
    for sc in &b.scenes { let ps: Vec<f64> = sc.candidates.iter().map(|c| c.p).collect(); println!("{} {:.2}", sc.object, ps.iter().cloned().fold(0.0, f64::max)); }
}
