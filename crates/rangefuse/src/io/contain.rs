//! Calls into third-party decoders that may panic on corrupt data (the laz crate's
//! arithmetic decoder and the e57 crate on fuzzed files): [`contained`] runs one so that
//! a panic becomes the caller's error, in the caller's one line, without the panic's
//! message and backtrace on stderr.
//!
//! The standard library prints a panic through the process's panic hook before
//! unwinding; `catch_unwind` alone keeps the process alive but not stderr clean. The
//! first call installs a hook that stays silent for panics of a thread inside
//! [`contained`] and hands every other panic to the hook that was there before.

use std::cell::Cell;
use std::panic::{catch_unwind, set_hook, take_hook, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    /// How many [`contained`] calls this thread is inside.
    static DEPTH: Cell<u32> = const { Cell::new(0) };
}

static HOOK: Once = Once::new();

/// Runs `f`; a panic in it (on this thread) is returned as `Err` with its message,
/// and printed nowhere.
pub fn contained<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    HOOK.call_once(|| {
        let previous = take_hook();
        set_hook(Box::new(move |info| {
            if DEPTH.with(Cell::get) == 0 {
                previous(info);
            }
        }));
    });
    DEPTH.with(|d| d.set(d.get() + 1));
    let r = catch_unwind(AssertUnwindSafe(f));
    DEPTH.with(|d| d.set(d.get() - 1));
    r.map_err(|e| {
        e.downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| e.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_is_an_error_with_its_message_and_the_depth_returns_to_zero() {
        assert_eq!(contained(|| 7), Ok(7));
        assert_eq!(
            contained(|| -> u8 { panic!("bad {}", 3) }),
            Err("bad 3".to_string())
        );
        assert_eq!(
            contained(|| -> u8 { panic!("plain") }),
            Err("plain".to_string())
        );
        // Nested: the inner panic is contained, the outer call goes on.
        assert_eq!(
            contained(|| contained(|| -> u8 { panic!("in") }).is_err()),
            Ok(true)
        );
        assert_eq!(DEPTH.with(Cell::get), 0);
    }
}
