//! `selftrig codegen`: a thin layer over `selftrig::codegen`.

use selftrig::codegen::{generate, Lang, Precision, Request};

use crate::args::{CodegenArgs, LangArg, PrecisionArg};
use crate::error::CliError;

/// Generate the files, write them all or nothing, say what was written.
pub fn codegen(a: &CodegenArgs) -> Result<(), CliError> {
    let p = crate::input::load(&a.scenario)?;
    let certificate = match &a.certificate {
        Some(f) => {
            let text = std::fs::read_to_string(f).map_err(|source| CliError::CertificateFile { path: f.clone(), source })?;
            Some((f.display().to_string(), text))
        }
        None => None,
    };
    let req = Request {
        strategy: a.strategy.clone(),
        lang: match a.target.lang {
            LangArg::C => Lang::C,
            LangArg::Rust => Lang::Rust,
        },
        prefix: a.target.prefix.clone(),
        precision: match a.target.precision {
            PrecisionArg::Double => Precision::Double,
            PrecisionArg::Single => Precision::Single,
        },
        certificate,
    };
    let g = generate(&p, &req).map_err(|source| CliError::Codegen { path: a.scenario.clone(), source })?;
    let files: Vec<(String, Vec<u8>)> = g.files.iter().map(|(n, t)| (n.clone(), t.clone().into_bytes())).collect();
    selftrig::report::files::write_all(&a.out, &files).map_err(CliError::Write)?;
    let names: Vec<String> = g.files.iter().map(|(n, _)| a.out.join(n).display().to_string()).collect();
    let mut text = format!("wrote {}\n", names.join(", "));
    if let Some(e) = g.single {
        text += &format!("{e}\n");
    }
    crate::stdout::print(&text)?;
    Ok(())
}
