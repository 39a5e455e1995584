//! The memory a drawing or scenario can make the loader take is bounded, whatever the input:
//! measured as the bytes the loading thread holds at the peak (allocation-counter). The bounds
//! are those stated in `map::bounds`.

use map::bounds::{MAX_DRAWING_COLUMNS, MAX_DRAWING_ROWS, MAX_FILE_BYTES};
use map::drawing::{DrawingOptions, parse_drawing};

/// The most bytes held beyond what was held before, while `work` ran: this thread's
/// allocations, counted by allocation-counter's global allocator.
fn peak_of<T>(work: impl FnOnce() -> T) -> (T, usize) {
    let mut result = None;
    let info = allocation_counter::measure(|| result = Some(work()));
    (result.expect("work ran"), info.bytes_max as usize)
}

const MB: usize = 1 << 20;

/// The largest grid a drawing can have, from a text of a few kilobytes: one row of 1000
/// columns, and 999 rows of one character below it.
fn widest_grid() -> String {
    let mut text = format!("1S{}2\n", "-".repeat(MAX_DRAWING_COLUMNS - 3));
    text.push_str(&"|\n".repeat(MAX_DRAWING_ROWS - 2));
    text.push_str("3\n");
    text
}

/// One test, so that nothing else allocates while it measures.
#[test]
fn no_drawing_or_scenario_makes_the_loader_hold_more_than_its_bound() {
    let options = DrawingOptions::default();

    // The largest grid, a million cells, from a 5 KB text: at most 16 MB.
    let text = widest_grid();
    let (layout, peak) = peak_of(|| parse_drawing(&text, &options));
    let layout = layout.unwrap();
    assert_eq!((layout.rows, layout.columns), (1000, 1000));
    assert!(peak < 16 * MB, "the widest grid took {peak} bytes");
    drop(layout);

    // 36 MB of drawing in memory (what took 1 GB before): refused at its 1001st row, holding
    // no more than the rows before it.
    let row = format!("{}\n", "-".repeat(MAX_DRAWING_COLUMNS - 1));
    let text = format!("1S-2\n\n\n{}", row.repeat(36_000));
    let (result, peak) = peak_of(|| parse_drawing(&text, &options).map(|_| ()));
    assert_eq!(
        result.unwrap_err().to_string(),
        "line 1001, column 1: the drawing has more than 1000 rows (a drawing is at most 1000 rows \
         of 1000 columns)"
    );
    assert!(peak < 8 * MB, "36 MB of drawing took {peak} bytes");
    drop(text);

    // The same on disk: refused before it is read.
    let dir = std::env::temp_dir().join(format!("pfnav-allocation-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let big = dir.join("big.map");
    std::fs::write(&big, "-".repeat(36_000_000)).unwrap();
    let (result, peak) = peak_of(|| map::scenario::load_drawing(&big, &options).map(|_| ()));
    assert!(result.unwrap_err().to_string().ends_with(
        "big.map: the file has 36000000 bytes: a scenario or drawing file is at most 1048576 \
             bytes (1 MiB)"
    ));
    assert!(peak < 64 << 10, "refusing a 36 MB file took {peak} bytes");

    // The largest scenario file: the widest grid inline, padded with comments to 1 MiB; the
    // whole loader (TOML, drawing, obstacles, the plant's checks) holds at most 64 MB.
    let mut scenario = format!(
        "path = [\"1\", \"2\"]\ndrawing = '''\n{}'''\n",
        widest_grid()
    );
    let padding = MAX_FILE_BYTES as usize - scenario.len();
    scenario.push_str(&format!("{}\n", "#".repeat(padding - 1)));
    assert_eq!(scenario.len() as u64, MAX_FILE_BYTES);
    let path = dir.join("largest.toml");
    std::fs::write(&path, &scenario).unwrap();
    let (result, peak) = peak_of(|| map::scenario::load(path.to_str().unwrap()).map(|_| ()));
    result.unwrap();
    assert!(peak < 64 * MB, "the largest scenario took {peak} bytes");

    std::fs::remove_dir_all(&dir).unwrap();
}
