//! The lumped fluid FMU: `liblumped.so`, packaged as `binaries/x86_64-linux/lumped.so` by
//! `fdem fmu SCENE` — an independent uniform-pressure fluid model ([`fdem_fmu::lumped`]) that
//! can replace the network fluid (`fdem run --fluid-fmu lumped.fmu`).

fdem_fmu::export_fmi3!(fdem_fmu::lumped::LumpedModel);

#[cfg(test)]
mod tests {
    #[test]
    fn exported_signatures_match_the_official_fmi3_headers() {
        fdem_fmu::header_check::check(super::FMI3_PROTOTYPES).unwrap();
    }
}
