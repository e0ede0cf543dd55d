use fdem_scene::report::{CaseOptions, Report};
use fdem_scene::Result;
pub fn run(_o: &CaseOptions) -> Result<Report> {
    Ok(Report::new("todo", vec![], false))
}
pub fn run_tension(_o: &CaseOptions) -> Result<Report> {
    Ok(Report::new("todo", vec![], false))
}
pub fn run_shear(_o: &CaseOptions) -> Result<Report> {
    Ok(Report::new("todo", vec![], false))
}
