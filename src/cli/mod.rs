//! The subcommands of the `seepsph` binary, one file each; `args` holds their options.
//! Each returns the process's exit code: 0 ok, 1 failed run, 2 bad input, 3 interrupted.

pub mod answer;
pub mod args;
pub mod bench;
pub mod check;
pub mod folder;
pub mod new;
pub mod render;
pub mod resume;
pub mod run;
pub mod sweep;

use args::{AdaptersArgs, ValidateArgs};
use std::path::PathBuf;
use std::process::ExitCode;

/// Without `XDG_RUNTIME_DIR` the GPU drivers (Mesa's Wayland and X11 paths) print errors on
/// a run that goes well: give the process a private one, `$TMPDIR/seepsph-runtime-UID`
/// (mode 0700, reused), and say nothing about it.
pub fn private_runtime_dir() {
    #[cfg(unix)]
    if std::env::var_os("XDG_RUNTIME_DIR").is_none_or(|v| v.is_empty()) {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
        let uid = std::fs::metadata("/proc/self")
            .map(|m| m.uid())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!("seepsph-runtime-{uid}"));
        let made = std::fs::DirBuilder::new()
            .mode(0o700)
            .create(&dir)
            .or_else(|e| match e.kind() {
                std::io::ErrorKind::AlreadyExists => Ok(()),
                _ => Err(e),
            });
        // Only a folder of ours that nobody else can read.
        let ours = std::fs::metadata(&dir)
            .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o077 == 0);
        if made.is_ok() && ours {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    }
}

/// `seepsph adapters`: the wgpu adapters, the one that would be picked marked `*`.
pub fn adapters(a: AdaptersArgs) -> ExitCode {
    let opts = seepsph::gpu::ContextOptions {
        backend: a.gpu_backend.or_else(|| std::env::var("WGPU_BACKEND").ok()),
        adapter: a.adapter,
        ..Default::default()
    };
    match seepsph::gpu::adapters::list_adapters(&opts) {
        Ok((list, picked)) => {
            if list.is_empty() {
                eprintln!(
                    "{}",
                    seepsph::gpu::GpuError::NoAdapter {
                        backends: "all".into()
                    }
                );
                return ExitCode::from(1);
            }
            for a in &list {
                let mark = if Some(a.index) == picked { "*" } else { " " };
                println!("{mark} {a}");
            }
            if seepsph::gpu::adapters::software_pick(&opts).is_some() {
                eprintln!(
                    "notice: * is a software adapter: `--backend gpu` runs on it, \
                     `--backend auto` (the default) takes the CPU path, faster here"
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `seepsph validate`: the cases run and compared, the table printed, validation.json.
pub fn validate(a: ValidateArgs) -> ExitCode {
    use seepsph::validate;
    if a.backend == seepsph::backend::Backend::Cpu && a.reorder.choice().is_some() {
        eprintln!(
            "error: `--reorder` = {:?} applies to the GPU path: with `--backend cpu` it would \
             change nothing (the CPU path always keeps its particles in cell order); leave it \
             out, or use `--backend gpu` or `auto`",
            a.reorder
        );
        return ExitCode::from(2);
    }
    let opts = validate::Options {
        backend: a.backend,
        gpu: a.gpu.options(),
        out: a.out,
        quick: a.quick,
        fine: a.fine,
        root: PathBuf::from("."),
        integrator: a.integrator,
        drag: a.drag,
        cfl: a.cfl,
        soil_gradient: a.soil_gradient,
        delta_form: a.delta_form,
        reorder: a.reorder.choice(),
    };
    match validate::run_cases(&a.names, &opts) {
        Ok(r) => {
            print!("{}", validate::table(&r));
            println!("{}", opts.out.join("validation.json").display());
            ExitCode::from(if r.pass { 0 } else { 1 })
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
