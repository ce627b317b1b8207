//! The Rust side of `benches/overhead.py`: read a cloud once, then time `crownshape::reconstruct`
//! on its points with the parameters the Python package passes (the report and metrics on),
//! printing each run's wall seconds and the process's CPU seconds on a line, then the peak
//! resident set (KB). With RUNS `-`,
//! one run per line read from stdin (a line `quit` ends), so a caller can alternate its calls
//! with this process's.
//!
//!     rust_reconstruct CLOUD RUNS|-

use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(path), Some(runs)) = (
        args.get(1),
        args.get(2).and_then(|r| {
            if r == "-" {
                Some(None)
            } else {
                r.parse::<usize>().ok().map(Some)
            }
        }),
    ) else {
        eprintln!("usage: rust_reconstruct CLOUD RUNS");
        std::process::exit(2);
    };
    let cloud = crownshape::read_points(path).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let params = crownshape::Params::default();
    let run = || {
        let cpu = cpu_seconds();
        let start = Instant::now();
        let crown = crownshape::reconstruct(&cloud.points, &params).expect("a crown");
        let seconds = start.elapsed().as_secs_f64();
        assert!(crown.is_valid());
        println!("{seconds} {}", cpu_seconds() - cpu);
    };
    match runs {
        Some(n) => (0..n).for_each(|_| run()),
        None => {
            for line in std::io::stdin().lines() {
                if line.map_or(true, |l| l.trim() == "quit") {
                    break;
                }
                run();
            }
        }
    }
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let peak = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .map(|v| v.trim().trim_end_matches(" kB").to_string())
        .unwrap_or_default();
    println!("peak_kb {peak}");
}

/// The CPU time of all this process's threads so far: the sum of the first field (nanoseconds
/// on a CPU) of every thread's `/proc/self/task/*/schedstat`, as Python's `time.process_time`
/// counts it (to the nanosecond, where `/proc/self/stat` counts ticks of 10 ms).
fn cpu_seconds() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return f64::NAN;
    };
    let nanos: u64 = tasks
        .filter_map(Result::ok)
        .filter_map(|task| std::fs::read_to_string(task.path().join("schedstat")).ok())
        .filter_map(|line| line.split_whitespace().next()?.parse::<u64>().ok())
        .sum();
    nanos as f64 * 1e-9
}
