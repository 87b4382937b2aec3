//! `tangle peaks` and `tangle entangle`: the analysis rules on one curve or one state.

use super::entanglement::{NetKind, mean_count, partners_with};
use super::peaks::PeakRule;
use std::fmt::Write as _;
use std::path::Path;

/// Bad input to one of these commands: the message names the file and what to fix.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// Reads the columns `extension_ratio` and `force_N` of a CSV force curve.
pub fn read_curve(path: &Path) -> Result<(Vec<f64>, Vec<f64>), InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("{}: cannot read: {e}", path.display())))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .map(|(_, l)| l.split(',').map(str::trim).collect())
        .unwrap_or_default();
    let find = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            InputError(format!(
                "{}: no column `{name}` in the header ({}); the curve needs columns \
                 `extension_ratio,force_N` (as pull.csv of `tangle scene` has)",
                path.display(),
                header.join(",")
            ))
        })
    };
    let (cu, cf) = (find("extension_ratio")?, find("force_N")?);
    let (mut u, mut f) = (Vec::new(), Vec::new());
    for (k, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let cell = |c: usize, name: &str| {
            cells
                .get(c)
                .and_then(|x| x.parse::<f64>().ok())
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    InputError(format!(
                        "{}:{}: `{name}` is not a finite number: `{}`",
                        path.display(),
                        k + 1,
                        cells.get(c).unwrap_or(&"")
                    ))
                })
        };
        u.push(cell(cu, "extension_ratio")?);
        f.push(cell(cf, "force_N")?);
    }
    Ok((u, f))
}

/// The report of `tangle peaks`: one line per peak, then `peaks: K`.
pub fn peaks_report(path: &Path, rule: &PeakRule) -> Result<String, InputError> {
    if !(rule.drop > 0.0 && rule.drop < 1.0) {
        return Err(InputError(format!(
            "--drop = {} must lie in (0, 1) (the paper's 10 % is 0.1)",
            rule.drop
        )));
    }
    if !(rule.floor_fraction >= 0.0 && rule.floor_fraction < 1.0) {
        return Err(InputError(format!(
            "--floor-fraction = {} must lie in [0, 1)",
            rule.floor_fraction
        )));
    }
    if !(rule.floor_force.is_finite() && rule.floor_force >= 0.0) {
        return Err(InputError(format!(
            "--floor-n = {} must be a force >= 0 N",
            rule.floor_force
        )));
    }
    let (u, f) = read_curve(path)?;
    let peaks = rule.find(&f);
    let mut out = format!(
        "# {}: {} samples, drop {}, floor {:.4e} N\n",
        path.display(),
        f.len(),
        rule.drop,
        rule.floor(&f)
    );
    for p in &peaks {
        let _ = writeln!(
            out,
            "peak {}: extension_ratio {:.6}, force_N {:.6e}, minimum_N {:.6e}",
            p.index, u[p.index], p.force, p.minimum
        );
    }
    let _ = writeln!(out, "peaks: {}", peaks.len());
    Ok(out)
}

/// The report of `tangle entangle`: the state's staples and partners, then `mean T: X`.
pub fn entangle_report(path: &Path, nets: NetKind, reciprocal: bool) -> Result<String, InputError> {
    let state = crate::checkpoint::read_state(path).map_err(|e| InputError(e.to_string()))?;
    let lists = partners_with(&state.world, nets, reciprocal);
    let links: usize = lists.iter().map(Vec::len).sum();
    Ok(format!(
        "# {}: {} staples, {} nets, {} counting, {links} partner entries\nmean T: {:.6}\n",
        path.display(),
        lists.len(),
        nets.name(),
        if reciprocal { "reciprocal" } else { "one-way" },
        mean_count(&lists)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("tangle-peaks-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn a_curve_file_gives_its_peaks_and_the_count_last() {
        let p = csv(
            "teeth.csv",
            "time_s,extension_ratio,force_N\n0,0,0\n1,0.1,1\n2,0.2,0.5\n3,0.3,2\n4,0.4,1\n",
        );
        let r = peaks_report(&p, &PeakRule::default()).unwrap();
        assert!(r.trim_end().ends_with("peaks: 2"), "{r}");
        assert!(r.contains("peak 3: extension_ratio 0.300000"), "{r}");
    }

    #[test]
    fn a_missing_column_or_a_bad_number_is_named() {
        let p = csv("bad.csv", "u,force\n0,1\n");
        let e = peaks_report(&p, &PeakRule::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("extension_ratio") && e.contains("bad.csv"),
            "{e}"
        );
        let p = csv("nan.csv", "extension_ratio,force_N\n0,1\n0.1,x\n");
        let e = peaks_report(&p, &PeakRule::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("nan.csv:3") && e.contains("force_N"), "{e}");
        let rule = PeakRule {
            drop: 1.5,
            ..PeakRule::default()
        };
        assert!(
            peaks_report(&p, &rule)
                .unwrap_err()
                .to_string()
                .contains("--drop")
        );
    }
}
