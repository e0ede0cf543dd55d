//! stub
use fdem_scene::report::{CaseOptions, Report};
pub fn fluid(_o: &CaseOptions) -> fdem_scene::Result<Report> {
    Ok(Report::new("fluid", vec![], true))
}
