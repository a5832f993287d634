//! The usage error ([`Usage`]: a bad argument or value of the command line)
//! and how the binary reports an error: one line ([`message`]) and its exit
//! code ([`exit_code`]).

/// A usage error: a bad argument or value of the command line, refused before
/// anything runs. The binary exits with code 2 for it (1 for every other error).
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// `bail!` for a [`Usage`] error.
macro_rules! usage {
    ($($t:tt)*) => { return Err(anyhow::Error::new($crate::error::Usage(format!($($t)*)))) };
}
pub(crate) use usage;

/// An error and its causes as one line, each cause once (a typed error that
/// prints its source inline would otherwise repeat it).
pub fn message(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for c in e.chain().map(|c| c.to_string()) {
        if !msg.contains(&c) {
            if !msg.is_empty() {
                msg += ": ";
            }
            msg += &c;
        }
    }
    worldgen::fsutil::one_line(&msg)
}

/// The exit code of a failed command: 2 for a [`Usage`] error anywhere in the
/// chain, else 1.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    if e.chain().any(|c| c.is::<Usage>()) {
        2
    } else {
        1
    }
}
