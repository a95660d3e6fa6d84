//! Self-checks of the point-cloud dynamics truth in `support/clouds.rs`.

#[path = "support/truth.rs"]
mod truth;

#[path = "support/clouds.rs"]
mod clouds;

use clouds::{DynScenario, Options};
use rand::rngs::StdRng;
use rand::SeedableRng;
use truth::rel_err;

#[test]
fn literal_sums_equal_momentum_derivatives() {
    let mut rng = StdRng::seed_from_u64(1);
    let mut worst: f64 = 0.0;
    let t = std::time::Instant::now();
    for i in 0..200 {
        let n = 1 + i % 6;
        let s = DynScenario::random(n, &Options::default(), &mut rng);
        worst = worst.max(rel_err(&s.momentum.d_p, &s.eq16));
        worst = worst.max(rel_err(&s.momentum.d_h_o, &s.eq24));
        worst = worst.max(rel_err(&s.momentum.eq32_by_momentum, &s.eq32));
    }
    eprintln!("worst {worst:e} in {:?}", t.elapsed());
    assert!(worst <= 1e-12);
}
