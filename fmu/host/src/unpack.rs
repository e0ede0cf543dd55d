//! Opening an FMU: unpack the archive (or use an unpacked directory), read its model
//! description, load its binary for this platform.

use crate::binding::Binding;
use crate::description::ModelDescription;
use std::path::{Path, PathBuf};

/// An opened FMU: its files, model description and loaded binary. Instances borrow it.
pub struct Fmu {
    /// Where the FMU's files are (`modelDescription.xml`, `binaries/`, `resources/`).
    pub dir: PathBuf,
    pub description: ModelDescription,
    pub binding: Binding,
    /// The `.fmu` given (for messages).
    pub origin: PathBuf,
    /// The unpacked copy of a `.fmu` archive, removed when the FMU is dropped.
    _unpacked: Option<tempfile::TempDir>,
}

/// The `binaries/` folder name of this platform (FMI 3.0 §2.5.1.4).
pub fn platform() -> String {
    format!("{}-{}", std::env::consts::ARCH, std::env::consts::OS)
}

impl Fmu {
    /// Opens `path`: a `.fmu` archive (unpacked into a temporary directory) or a directory
    /// holding an unpacked FMU.
    pub fn open(path: &Path) -> Result<Fmu, String> {
        let show = path.display();
        let (dir, unpacked) = if path.is_dir() {
            (path.to_path_buf(), None)
        } else {
            let file = std::fs::File::open(path).map_err(|e| format!("{show}: {e}"))?;
            let mut zip = zip::ZipArchive::new(file)
                .map_err(|e| format!("{show}: not an FMU archive (zip): {e}"))?;
            let tmp = tempfile::Builder::new()
                .prefix("fdem-fmu-")
                .tempdir()
                .map_err(|e| format!("{show}: cannot make a directory to unpack into: {e}"))?;
            zip.extract(tmp.path())
                .map_err(|e| format!("{show}: cannot unpack: {e}"))?;
            (tmp.path().to_path_buf(), Some(tmp))
        };
        let md_path = dir.join("modelDescription.xml");
        let text = std::fs::read_to_string(&md_path)
            .map_err(|e| format!("{show}: modelDescription.xml: {e}"))?;
        let description = ModelDescription::parse(&text, &format!("{show}: modelDescription.xml"))?;
        let lib = dir.join("binaries").join(platform()).join(format!(
            "{}{}",
            description.model_identifier,
            std::env::consts::DLL_SUFFIX
        ));
        if !lib.is_file() {
            return Err(format!(
                "{show}: no binary for this platform ({} missing)",
                lib.strip_prefix(&dir).unwrap_or(&lib).display()
            ));
        }
        let binding = Binding::load(&lib).map_err(|e| format!("{show}: {e}"))?;
        Ok(Fmu {
            dir,
            description,
            binding,
            origin: path.to_path_buf(),
            _unpacked: unpacked,
        })
    }

    /// The `resources/` directory as the FMI resource path (absolute, with a trailing slash).
    pub fn resource_path(&self) -> Result<String, String> {
        let r = self.dir.join("resources");
        let abs = std::fs::canonicalize(&r).unwrap_or(r);
        let mut s = abs
            .to_str()
            .ok_or_else(|| format!("{}: resource path is not UTF-8", self.origin.display()))?
            .to_owned();
        s.push('/');
        Ok(s)
    }
}
