//! `cargo run --release -p packaging [-- OPTIONS]`: builds, checks and zips
//! every FMU of the workspace into `target/fmu/`. Exits non-zero, naming the
//! problem, if any step fails for any FMU.

use packaging::cargo::{self, Build};
use packaging::fmus::{FmuCrate, FMUS};
use packaging::platforms::AddedBinaries;
use packaging::{fmi3, package, Options};
use std::process::ExitCode;

const USAGE: &str = "usage: cargo run --release -p packaging -- [--portable] [--add-binary PLATFORM=DIR]...

  --portable                 build the Linux libraries with cargo-zigbuild for glibc 2.17, so they load on
                             any x86-64 Linux since 2014 (RHEL 7, Ubuntu 14.04); refuse any that needs more.
                             cargo-zigbuild is looked for on PATH, then in .venv/bin (tests/setup-python.sh)
  --add-binary PLATFORM=DIR  add the libraries built on another platform. DIR is that build's target/release,
                             holding fmu_plant.dll, fmu_controller.dll and fmu_specimen.dll (libfmu_*.dylib on
                             macOS). FMI 2.0 names (win64, win32, darwin64, linux32) add to target/fmu/*.fmu and
                             need the fmi2* exports of a plain build; FMI 3.0 tuples (x86_64-windows,
                             x86-windows, x86_64-darwin, aarch64-darwin, aarch64-linux, x86-linux) add to
                             target/fmu/fmi3/*.fmu and need the fmi3* exports of a build with the features
                             fmu-plant/fmi3,fmu-controller/fmi3,fmu-specimen/fmi3";

/// The options, or `None` for `--help`.
fn options(args: &[String], ws: &cargo::Workspace) -> Result<Option<Options>, String> {
    let mut build = Build::Host;
    let mut added: Vec<AddedBinaries> = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--portable" => build = Build::Portable { zigbuild: cargo::find_zigbuild(ws)? },
            "--add-binary" => {
                let spec = it.next().ok_or("--add-binary needs PLATFORM=DIR")?;
                let b = AddedBinaries::parse(spec)?;
                if added.iter().any(|x| x.platform == b.platform) {
                    return Err(format!("--add-binary {spec:?}: {} is given twice", b.platform.dir()));
                }
                added.push(b);
            }
            "-h" | "--help" => return Ok(None),
            other => return Err(format!("unknown argument {other:?}\n{USAGE}")),
        }
    }
    Ok(Some(Options { build, added, out_dir: packaging::fmu_dir() }))
}

fn main() -> ExitCode {
    let ws = match cargo::workspace() {
        Ok(ws) => ws,
        Err(e) => {
            eprintln!("packaging: {e}");
            return ExitCode::FAILURE;
        }
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = match options(&args, &ws) {
        Ok(Some(o)) => o,
        Ok(None) => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("packaging: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = cargo::build_release(&ws, FMUS, &options.build) {
        eprintln!("packaging: {e}");
        return ExitCode::FAILURE;
    }
    let mut failed = false;
    let mut packaged2 = Vec::new();
    for fmu in FMUS {
        match package(&ws, fmu, &options) {
            Ok(p) => {
                packaged2.push((fmu, p.path.clone()));
                println!(
                    "{}: {} ({} bytes), GUID {}, {} variables, {} values read back, {}",
                    fmu.model_identifier,
                    p.path.display(),
                    p.size,
                    p.guid,
                    p.variables,
                    p.values_read,
                    p.platforms.join("; ")
                )
            }
            Err(problems) => {
                failed = true;
                eprintln!("packaging: {} ({}) is not packaged:", fmu.model_identifier, fmu.package);
                for p in problems {
                    eprintln!("  - {p}");
                }
            }
        }
    }
    failed |= !package_fmi3(&ws, &options, &packaged2);
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// The FMI 3.0 variants of the FMUs packaged for FMI 2.0 (whose descriptions
/// give their documentation pages). False if any step failed.
fn package_fmi3(ws: &cargo::Workspace, options: &Options, packaged2: &[(&FmuCrate, std::path::PathBuf)]) -> bool {
    let crates: Vec<FmuCrate> = packaged2.iter().map(|(f, _)| **f).collect();
    if let Err(e) = fmi3::build_release(ws, &crates, &options.build) {
        eprintln!("packaging: FMI 3.0: {e}");
        return false;
    }
    let mut ok = true;
    for (fmu, path2) in packaged2 {
        let result =
            fmi3::fmi2_description(path2).map_err(|e| vec![e]).and_then(|md2| fmi3::package(ws, fmu, options, &md2));
        match result {
            Ok(p) => println!(
                "{} (FMI 3.0): {} ({} bytes), instantiationToken {}, {} variables, {}",
                fmu.model_identifier,
                p.path.display(),
                p.size,
                p.guid,
                p.variables,
                p.platforms.join("; ")
            ),
            Err(problems) => {
                ok = false;
                eprintln!("packaging: {} (FMI 3.0) is not packaged:", fmu.model_identifier);
                for p in problems {
                    eprintln!("  - {p}");
                }
            }
        }
    }
    ok
}
