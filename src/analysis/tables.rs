//! The analysis' files: state files of a chain folder, text written atomically, and CSV tables
//! gathered into one HDF5 file.

use std::path::{Path, PathBuf};

pub(super) fn files(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.retain(|p| {
        p.is_file()
            && p.file_name().is_some_and(|n| {
                let n = n.to_string_lossy();
                crate::pipeline::job::is_state_file(&n) && n.starts_with(prefix)
            })
    });
    v.sort();
    v
}

pub(super) fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// Units of an analysis column, from its name.
pub(super) fn column_units(name: &str) -> &'static str {
    match name {
        n if n.ends_with("_N") => "N",
        n if n.ends_with("_deg") => "deg",
        "extension_ratio" | "r_squared" | "count" | "cycles" | "seed" | "staple" => "1",
        n if n.starts_with("mean_T") => "1",
        "formed_rate" | "lost_rate" | "net_rate" => "1/cycle (vibration) or 1/(u/L) (pull)",
        "rate_interval" | "at" => "cycles (vibration) or u/L (pull)",
        "param1" | "param2" => {
            "law-dependent: weibull k (1), λ (N); normal μ, σ (N); lognormal μ, σ of ln(F/N); exponential rate (1/N)"
        }
        _ => "1",
    }
}

/// Writes CSV tables into one HDF5 file, a group per table and a dataset per column (numbers as
/// float64, text columns as strings), each with a `units` attribute.
pub(super) fn write_h5(path: &Path, tables: &[(&str, &str)]) -> anyhow::Result<()> {
    use hdf5::types::VarLenUnicode;
    let tmp = path.with_extension("h5.tmp");
    {
        let f = hdf5::File::create(&tmp)?;
        f.new_attr::<u32>()
            .create("schema_version")?
            .write_scalar(&crate::checkpoint::SCHEMA_VERSION)?;
        for (group, csv) in tables {
            let g = f.create_group(group)?;
            let mut lines = csv.lines();
            let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
            let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
            for (c, name) in header.iter().enumerate() {
                let cells: Vec<&str> = rows
                    .iter()
                    .map(|r| r.get(c).copied().unwrap_or(""))
                    .collect();
                let numbers: Option<Vec<f64>> =
                    cells.iter().map(|x| x.parse::<f64>().ok()).collect();
                let ds = match numbers {
                    Some(v) => g
                        .new_dataset_builder()
                        .with_data(&ndarray::Array1::from(v))
                        .create(*name)?,
                    None => {
                        let v: Vec<VarLenUnicode> = cells
                            .iter()
                            .map(|x| x.parse().unwrap_or_default())
                            .collect();
                        g.new_dataset_builder()
                            .with_data(&ndarray::Array1::from(v))
                            .create(*name)?
                    }
                };
                let u: VarLenUnicode = column_units(name).parse().unwrap_or_default();
                ds.new_attr::<VarLenUnicode>()
                    .create("units")?
                    .write_scalar(&u)?;
            }
        }
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}
