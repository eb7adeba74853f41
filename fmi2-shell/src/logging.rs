//! Messages to the master's logger, filtered by the FMI log categories.

use fmi_raw::fmi2::{fmi2CallbackFunctions, fmi2Status};
use model_description::LOG_CATEGORIES;
use std::ffi::{c_char, c_void, CString};

/// One bit per entry of [`LOG_CATEGORIES`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Categories(u32);

impl Categories {
    pub const NONE: Categories = Categories(0);
    pub const ALL: Categories = Categories((1 << LOG_CATEGORIES.len()) - 1);

    pub fn index(name: &str) -> Option<usize> {
        LOG_CATEGORIES.iter().position(|(n, _)| *n == name)
    }

    pub fn set(&mut self, index: usize, on: bool) {
        if on {
            self.0 |= 1 << index;
        } else {
            self.0 &= !(1 << index);
        }
    }

    fn has(self, name: &str) -> bool {
        Self::index(name).is_some_and(|i| self.0 & (1 << i) != 0)
    }
}

/// The master's callbacks and this instance's name and categories.
pub struct Logger {
    sink: Sink,
    instance_name: CString,
    pub categories: Categories,
}

/// Where messages go: FMI 2.0's printf-like logger, or FMI 3.0's
/// `fmi3LogMessageCallback`, whose messages are rewritten by `rename` so that
/// the shell's function names are those of the standard the master called.
#[derive(Clone, Copy)]
enum Sink {
    Fmi2(fmi2CallbackFunctions),
    Fmi3 { env: *mut c_void, log: Fmi3Log, rename: fn(&str) -> String },
}

/// `fmi3LogMessageCallback`, spelled here so that this crate needs no FMI 3.0 types.
pub type Fmi3Log = unsafe extern "C" fn(*mut c_void, fmi2Status, *const c_char, *const c_char);

// SAFETY: the callbacks struct holds raw pointers owned by the master; the
// standard lets the instance call them from whichever thread calls the instance.
unsafe impl Send for Logger {}

impl Logger {
    /// `callbacks.logger` must be non-null; fmi2Instantiate checks it.
    pub fn new(callbacks: fmi2CallbackFunctions, instance_name: CString, on: bool) -> Self {
        Logger {
            sink: Sink::Fmi2(callbacks),
            instance_name,
            categories: if on { Categories::ALL } else { Categories::NONE },
        }
    }

    /// A logger for an FMI 3.0 instance: `log` is the master's callback (with
    /// FMI 3.0's status values, the same numbers as FMI 2.0's) and `rename`
    /// turns the FMI 2.0 names in a message into FMI 3.0 ones.
    pub fn new_fmi3(env: *mut c_void, log: Fmi3Log, rename: fn(&str) -> String, name: CString, on: bool) -> Self {
        Logger {
            sink: Sink::Fmi3 { env, log, rename },
            instance_name: name,
            categories: if on { Categories::ALL } else { Categories::NONE },
        }
    }

    /// Errors and fatal errors are always reported, so that no misuse is silent.
    /// Other messages go out only when their category (or logAll) is on.
    fn enabled(&self, status: fmi2Status, category: &str) -> bool {
        matches!(status, fmi2Status::fmi2Error | fmi2Status::fmi2Fatal)
            || self.categories.has(category)
            || self.categories.has("logAll")
    }

    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        if !self.enabled(status, category) {
            return;
        }
        let callbacks = match self.sink {
            Sink::Fmi2(c) => c,
            Sink::Fmi3 { env, log, rename } => {
                let msg = CString::new(rename(message).replace('\0', " ")).unwrap_or_default();
                let cat = CString::new(category).unwrap_or_default();
                // SAFETY: the master's fmi3LogMessageCallback, given at instantiation; both strings are
                // NUL-terminated and live until the call returns.
                unsafe { log(env, status, cat.as_ptr(), msg.as_ptr()) };
                return;
            }
        };
        let Some(logger) = callbacks.logger else { return };
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let cat = CString::new(category).unwrap_or_default();
        // SAFETY: the logger is the master's printf-like callback; the format "%s"
        // consumes exactly the one NUL-terminated string argument passed, and every
        // pointer lives until the call returns.
        unsafe {
            logger(
                callbacks.componentEnvironment,
                self.instance_name.as_ptr(),
                status,
                cat.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            );
        }
    }

    pub fn error(&self, message: &str) {
        self.log(fmi2Status::fmi2Error, "logStatusError", message);
    }

    pub fn fatal(&self, message: &str) {
        self.log(fmi2Status::fmi2Fatal, "logStatusFatal", message);
    }

    pub fn warning(&self, message: &str) {
        self.log(fmi2Status::fmi2Warning, "logStatusWarning", message);
    }

    pub fn event(&self, message: &str) {
        self.log(fmi2Status::fmi2OK, "logEvents", message);
    }

    /// As [`Self::event`], but the message is built only when logEvents is on,
    /// so an event nobody asked for costs no allocation.
    pub fn event_with(&self, message: impl FnOnce() -> String) {
        if self.enabled(fmi2Status::fmi2OK, "logEvents") {
            self.event(&message());
        }
    }
}

/// Collects a model's messages during one call; the call returns fmi2Warning
/// when any warning was logged.
pub(crate) struct CallLog<'a> {
    pub logger: &'a Logger,
    pub warned: bool,
}

impl crate::model::Log for CallLog<'_> {
    fn warning(&mut self, msg: &str) {
        self.warned = true;
        self.logger.warning(msg);
    }
    fn event(&mut self, msg: &str) {
        self.logger.event(msg);
    }
}
