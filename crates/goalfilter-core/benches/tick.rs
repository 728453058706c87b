//! One workload step (input, tick, integrate) at N = 4, 16, 64, 256 particles, on the shared
//! synthetic workload
//! (`cargo bench -p goalfilter-core`). `goalfilter bench tick --json` reports percentiles.

use std::time::Duration;

use goalfilter_core::Config;
use goalfilter_core::workload::Workload;

fn main() {
    divan::main();
}

#[divan::bench(args = [4, 16, 64, 256], sample_count = 1000, sample_size = 100)]
fn tick(bencher: divan::Bencher, particles: usize) {
    let mut w = Workload::ring(particles, Duration::from_millis(1), Config::default())
        .expect("the default config is valid");
    for _ in 0..2_000 {
        w.step();
    }
    bencher.bench_local(|| {
        let input = w.input();
        let command = w.controller.tick(divan::black_box(&input), &w.state);
        w.advance(&command);
        command
    });
}
