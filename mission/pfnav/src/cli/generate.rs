//! `pfnav gen FILE`: prints a file generated from the Rust declarations it mirrors, which the
//! repository keeps checked in (the Python kit's `frames.py` and `args.py`). A unit test fails
//! while a checked-in file is not what this command prints.

use std::process::ExitCode;

/// Arguments of `pfnav gen`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  pfnav gen python > examples/python/pfnav/frames.py
  pfnav gen python-args > examples/python/pfnav/args.py")]
pub struct GenArgs {
    /// The file to print.
    #[arg(value_enum)]
    pub file: Generated,
}

/// A generated file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Generated {
    /// examples/python/pfnav/frames.py: every frame as a ctypes structure, from the frames'
    /// layouts.
    Python,
    /// examples/python/pfnav/args.py: the flags a module process is given, from `pfnav node`'s
    /// arguments.
    PythonArgs,
}

impl Generated {
    /// Its text.
    pub fn text(self) -> String {
        match self {
            Self::Python => launch::python::frames_module(),
            Self::PythonArgs => launch::python::args_module(),
        }
    }
}

/// Runs `pfnav gen`.
pub fn run(args: GenArgs) -> anyhow::Result<ExitCode> {
    print!("{}", args.file.text());
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    /// Where the repository keeps `file`, from its root.
    fn path(file: Generated) -> &'static str {
        match file {
            Generated::Python => "examples/python/pfnav/frames.py",
            Generated::PythonArgs => "examples/python/pfnav/args.py",
        }
    }

    #[test]
    fn every_checked_in_generated_file_is_what_pfnav_gen_prints() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for file in Generated::value_variants() {
            let name = file.to_possible_value().unwrap().get_name().to_owned();
            let checked_in = std::fs::read_to_string(root.join(path(*file)))
                .unwrap_or_else(|e| panic!("{}: {e}", path(*file)));
            assert!(
                checked_in == file.text(),
                "{} is not what `pfnav gen {name}` prints: run `pfnav gen {name} > {}`",
                path(*file),
                path(*file)
            );
        }
    }
}
