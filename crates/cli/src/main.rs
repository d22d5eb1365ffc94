//! `ormp`: every ORMP layer from the shell. Each subcommand parses and validates its flags,
//! calls one library function and prints JSON (to stdout unless `--out` names a file).

mod cmd;
mod output;

use clap::Parser;

fn main() -> std::process::ExitCode {
    // `ormp update --mission ...` is the mission form of `update`, with its own arguments.
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    let mission_update = args.get(1).is_some_and(|a| a == "update")
        && args.iter().any(|a| {
            let a = a.to_string_lossy();
            a == "--mission" || a.starts_with("--mission=")
        });
    let result = if mission_update {
        let rest = std::iter::once(std::ffi::OsString::from("ormp update"))
            .chain(args.into_iter().skip(2));
        cmd::replan::MissionUpdateCli::parse_from(rest).run()
    } else {
        cmd::run(cmd::Cli::parse())
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_chain(&e));
            // `plan --mission` errors carry their kind: 3 bad input, 4 no path, 5 simulator.
            let code = e.downcast_ref::<cmd::MissionExit>().map_or(1, |m| m.0);
            std::process::ExitCode::from(u8::try_from(code).unwrap_or(1))
        }
    }
}

/// The error and its causes, each cause once: library errors already quote their source in
/// their message, so a cause whose text the message contains is not repeated.
fn error_chain(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if c.is_empty() {
            continue;
        }
        if !text.contains(&c) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&c);
        }
    }
    text
}
