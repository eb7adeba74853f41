//! Sets GENERATION_DATE_AND_TIME for `generationDateAndTime`: the date of the
//! commit being built (or SOURCE_DATE_EPOCH, the reproducible-builds
//! convention), never the clock, so two builds of one commit give the same
//! XML. Empty when neither is known (a tarball without git).

use std::path::PathBuf;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// Seconds since 1970 → `YYYY-MM-DDThh:mm:ssZ` (civil from days, Howard Hinnant's algorithm).
fn iso8601(secs: i64) -> String {
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}

fn main() {
    println!("cargo:rerun-if-env-changed=SOURCE_DATE_EPOCH");
    let epoch = match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(s) => s.trim().parse::<i64>().ok(),
        Err(_) => git(&["log", "-1", "--format=%ct"]).and_then(|s| s.parse().ok()),
    };
    // A new commit moves HEAD or the branch it names (loose or packed).
    if let (Some(dir), Some(common)) =
        (git(&["rev-parse", "--absolute-git-dir"]), git(&["rev-parse", "--path-format=absolute", "--git-common-dir"]))
    {
        let branch = git(&["symbolic-ref", "-q", "HEAD"]).map(|b| PathBuf::from(&common).join(b));
        let files = [Some(PathBuf::from(&dir).join("HEAD")), branch, Some(PathBuf::from(&common).join("packed-refs"))];
        // Only files that exist: cargo reruns the script at every build for a missing one.
        for f in files.into_iter().flatten().filter(|f| f.is_file()) {
            println!("cargo:rerun-if-changed={}", f.display());
        }
    }
    println!("cargo:rustc-env=GENERATION_DATE_AND_TIME={}", epoch.map(iso8601).unwrap_or_default());
}
