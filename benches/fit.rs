//! Fitting throughput: points per second of `terrain::fit` at a fixed tolerance on
//! synthetic multibeam surveys of one extent at growing density, so that how the time
//! grows with the points is read off one run. `FIT_BENCH_MAX` (default 100000) sets the
//! largest survey (`FIT_BENCH_MAX=1000000` adds 3e5 and 1e6, whose 10 samples take many
//! minutes); docs/terrain.md's 1e6-point figures come from five runs of the command
//! line, timed by `/usr/bin/time`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use dunetess::terrain::fit::{FitOptions, fit};
use dunetess::terrain::synth::{SynthSpec, generate};

fn survey(points: usize) -> dunetess::terrain::PointCloud {
    let spec = SynthSpec {
        points,
        epochs: 1,
        // 400 m x 300 m of the default dune field: the density of a real multibeam
        // survey (a few points per square metre) is reached at 1e6 points.
        extent: [400.0, 300.0],
        ..SynthSpec::default()
    };
    let s = generate(&spec).expect("the spec is valid");
    s.epochs.into_iter().next().expect("one epoch").cloud
}

fn bench_fit(c: &mut Criterion) {
    let max: usize = std::env::var("FIT_BENCH_MAX")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    let mut group = c.benchmark_group("fit_5cm");
    group.sample_size(10);
    for n in [10_000usize, 30_000, 100_000, 300_000, 1_000_000] {
        if n > max {
            break;
        }
        let cloud = survey(n);
        let opts = FitOptions::default();
        group.throughput(Throughput::Elements(cloud.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &cloud, |b, cloud| {
            b.iter(|| fit(cloud, &opts, |_| {}).expect("fits"));
        });
    }
    group.finish();
}

criterion_group!(benches, bench_fit);
criterion_main!(benches);
