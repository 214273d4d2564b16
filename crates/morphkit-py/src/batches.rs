//! Batch manifests and jobs.

use super::*;

pub(crate) fn job_dict<'py>(
    py: Python<'py>,
    j: &morphkit::batch::Job,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("line", j.line)?;
    d.set_item("image", &j.image)?;
    d.set_item("from", &j.from)?;
    d.set_item("to", &j.to)?;
    d.set_item("output", &j.output)?;
    d.set_item("method", j.method.name())?;
    Ok(d)
}

/// The jobs of a batch manifest (JSON lines, or CSV with a header for a *.csv file, as
/// `morphkit batch` reads it; relative paths
/// resolved against the manifest's folder), in line order: dicts with "line", "image",
/// "from", "to", "output", "method" — or, for a line that is not a valid job, "line" and
/// "error" (the message). Relative outputs go to output_dir when given (as
/// `morphkit batch --output-dir`). Plain dicts: they pickle, for Dask or multiprocessing.
#[pyfunction]
#[pyo3(signature = (path, output_dir = None))]
pub(crate) fn read_manifest<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    output_dir: Option<std::path::PathBuf>,
) -> PyResult<Bound<'py, PyList>> {
    let jobs = morphkit::batch::read_manifest(&path, output_dir.as_deref()).map_err(input)?;
    let out = PyList::empty(py);
    for j in jobs {
        match j {
            Ok(j) => out.append(job_dict(py, &j)?)?,
            Err(e) => {
                let d = PyDict::new(py);
                d.set_item("line", e.line)?;
                d.set_item("error", e.to_string())?;
                out.append(d)?;
            }
        }
    }
    Ok(out)
}

/// Runs one job dict of read_manifest: "skipped" if its output exists, else warps the
/// image and writes the output atomically, "done". Bad input raises InputError with the
/// message `morphkit batch` reports ("MANIFEST line N: …").
#[pyfunction]
#[pyo3(signature = (job, manifest = "manifest"))]
pub(crate) fn run_job(
    py: Python<'_>,
    job: &Bound<'_, PyDict>,
    manifest: &str,
) -> PyResult<&'static str> {
    let get = |k: &str| -> PyResult<Bound<PyAny>> {
        job.get_item(k)?
            .ok_or_else(|| input(format!("job: \"{k}\" is missing")))
    };
    if let Some(e) = job.get_item("error")? {
        return Err(input(e.extract::<String>()?));
    }
    let method_name: String = get("method")?.extract()?;
    let j = morphkit::batch::Job {
        line: get("line")?.extract()?,
        image: get("image")?.extract()?,
        from: get("from")?.extract()?,
        to: get("to")?.extract()?,
        output: get("output")?.extract()?,
        method: self::method(&method_name, 0.0)?,
    };
    let r = py
        .allow_threads(|| morphkit::batch::run_job(&j, manifest))
        .map_err(input)?;
    Ok(match r {
        morphkit::batch::Outcome::Done => "done",
        morphkit::batch::Outcome::Skipped => "skipped",
    })
}
