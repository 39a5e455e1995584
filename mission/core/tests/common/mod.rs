//! Shared by the mission's integration tests that run many in-process runs (each uses a part).

#![allow(dead_code)]

use std::sync::Mutex;
use std::thread;

/// `run` of every job on as many threads as there are cores, the results in the jobs' order.
pub fn in_parallel<J: Sync, R: Send>(jobs: &[J], run: impl Fn(&J) -> R + Sync) -> Vec<R> {
    let next = Mutex::new(0usize);
    let results = Mutex::new(Vec::with_capacity(jobs.len()));
    let workers = thread::available_parallelism().map_or(2, usize::from);
    thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let index = {
                        let mut next = next.lock().unwrap();
                        let index = *next;
                        *next += 1;
                        index
                    };
                    let Some(job) = jobs.get(index) else {
                        break;
                    };
                    let result = run(job);
                    results.lock().unwrap().push((index, result));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|(index, _)| *index);
    assert_eq!(results.len(), jobs.len());
    results.into_iter().map(|(_, result)| result).collect()
}

/// How many threads [`in_parallel`] uses.
pub fn workers() -> usize {
    thread::available_parallelism().map_or(2, usize::from)
}
