//! Per-instance collection of the messages an FMU logs.
//!
//! Each [`Instance`](super::Instance) owns a boxed `LogEnv` whose address is passed to
//! `fmi2Instantiate` as `componentEnvironment`. The FMU calls the C shim `hssv_cosim_logger`
//! (`logger.c`) with that pointer; the shim formats the message and calls `log_sink`, the first
//! field of `LogEnv`, which stores the message and prints it if the verbosity asks for it.
//! Errors returned by the instance carry the messages logged during the failing call.

use std::collections::VecDeque;
use std::ffi::{CStr, c_char, c_void};
use std::fmt;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use super::error::Status;
use super::ffi::{self, CallbackFunctions, RawStatus};

/// How many of the most recent messages an instance keeps.
const KEPT_MESSAGES: usize = 1000;

/// Which messages the master prints to stderr (all are collected regardless).
///
/// Its command-line names (`--log-level off|error|warning|info|debug`) are given in
/// [`super::cli`], so that this module names no command-line parser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub enum LogLevel {
    /// Print nothing.
    Off,
    /// Print messages logged with status Error or Fatal.
    Error,
    /// Also print Warning and Discard messages (the default).
    #[default]
    Warning,
    /// Print every message the FMU logs.
    Info,
    /// Like `info`, and also switch the FMU's own debug logging on (`loggingOn`,
    /// `fmi2SetDebugLogging` for all categories).
    Debug,
}

impl LogLevel {
    /// Whether a message with `status` is printed at this level.
    pub fn prints(self, status: Status) -> bool {
        match self {
            LogLevel::Off => false,
            LogLevel::Error => matches!(status, Status::Error | Status::Fatal),
            LogLevel::Warning => !matches!(status, Status::Ok | Status::Pending),
            LogLevel::Info | LogLevel::Debug => true,
        }
    }
}

/// One message an FMU sent to the logger, already formatted.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMessage {
    /// The instance name the FMU passed (normally the one it was instantiated with).
    pub instance: String,
    /// The status the FMU logged with.
    pub status: Status,
    /// The log category (may be empty).
    pub category: String,
    /// The formatted message text.
    pub message: String,
}

impl fmt::Display for LogMessage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}] {}", self.instance, self.status)?;
        if !self.category.is_empty() {
            write!(f, " {}", self.category)?;
        }
        write!(f, ": {}", self.message)
    }
}

/// The messages of one instance.
#[derive(Debug)]
pub struct LogSink {
    level: LogLevel,
    /// Number of messages received so far (the sequence number of the next one).
    received: AtomicU64,
    /// The most recent messages with their sequence numbers.
    kept: Mutex<VecDeque<(u64, LogMessage)>>,
}

impl LogSink {
    fn new(level: LogLevel) -> LogSink {
        LogSink {
            level,
            received: AtomicU64::new(0),
            kept: Mutex::new(VecDeque::new()),
        }
    }

    fn push(&self, message: LogMessage) {
        if self.level.prints(message.status) {
            eprintln!("{message}");
        }
        let seq = self.received.fetch_add(1, Ordering::Relaxed);
        let mut kept = self
            .kept
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if kept.len() == KEPT_MESSAGES {
            kept.pop_front();
        }
        kept.push_back((seq, message));
    }

    /// The sequence number the next message will get; pass it to [`LogSink::since`] later.
    #[inline]
    pub fn mark(&self) -> u64 {
        self.received.load(Ordering::Relaxed)
    }

    /// The kept messages received since `mark`.
    pub fn since(&self, mark: u64) -> Vec<LogMessage> {
        let kept = self
            .kept
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        kept.iter()
            .filter(|(seq, _)| *seq >= mark)
            .map(|(_, m)| m.clone())
            .collect()
    }

    /// All kept messages (at most the last 1000).
    pub fn messages(&self) -> Vec<LogMessage> {
        self.since(0)
    }
}

/// The `componentEnvironment` of one instance. `#[repr(C)]` with the sink function first: the C
/// shim reads that field (see `hssv_cosim_env` in `logger.c`).
#[repr(C)]
pub(crate) struct LogEnv {
    forward:
        unsafe extern "C" fn(*mut c_void, *const c_char, RawStatus, *const c_char, *const c_char),
    pub(crate) sink: LogSink,
}

impl LogEnv {
    /// A new environment, boxed so that its address stays fixed for the FMU.
    pub(crate) fn new(level: LogLevel) -> Box<LogEnv> {
        Box::new(LogEnv {
            forward: log_sink,
            sink: LogSink::new(level),
        })
    }
}

/// An `fmi2CallbackFunctions` struct wired to the master's logger shim, with the sink that collects
/// what the FMU logs: what [`Instance`](super::Instance) passes to `fmi2Instantiate`, available on
/// its own for callers that drive an FMU through the raw [`ffi::Functions`] table (tests of
/// NULL arguments or broken call sequences the safe wrapper cannot express).
///
/// Both parts are boxed so their addresses stay fixed; keep the value alive until after
/// `fmi2FreeInstance` of every instance created with it.
pub struct RawCallbacks {
    env: Box<LogEnv>,
    callbacks: Box<CallbackFunctions>,
}

impl std::fmt::Debug for RawCallbacks {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RawCallbacks")
            .field("sink", &self.env.sink)
            .finish()
    }
}

impl RawCallbacks {
    /// Callbacks whose logger stores every message (and prints those `level` asks for).
    pub fn new(level: LogLevel) -> RawCallbacks {
        let env = LogEnv::new(level);
        let env_ptr = &*env as *const LogEnv as *mut c_void;
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(ffi::hssv_cosim_logger),
            allocate_memory: Some(ffi::hssv_cosim_calloc),
            free_memory: Some(ffi::hssv_cosim_free),
            step_finished: None,
            component_environment: env_ptr,
        });
        RawCallbacks { env, callbacks }
    }

    /// The struct to pass as `functions` to `fmi2Instantiate`; valid while `self` lives.
    pub fn as_ptr(&self) -> *const CallbackFunctions {
        &*self.callbacks
    }

    /// The messages logged through these callbacks.
    pub fn sink(&self) -> &LogSink {
        &self.env.sink
    }
}

/// Copies a possibly NULL C string.
///
/// # Safety
/// `text` is NULL or points to a NUL-terminated string.
unsafe fn lossy(text: *const c_char) -> String {
    if text.is_null() {
        String::new()
    } else {
        // SAFETY: non-NULL and NUL-terminated by the caller's contract.
        unsafe { CStr::from_ptr(text) }
            .to_string_lossy()
            .into_owned()
    }
}

/// Receives one formatted message from the C shim.
///
/// # Safety
/// `env` is NULL or the address of a live [`LogEnv`]; the strings are NULL or NUL-terminated.
unsafe extern "C" fn log_sink(
    env: *mut c_void,
    instance: *const c_char,
    status: RawStatus,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // A panic must not unwind into the FMU's C frames.
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: the shim only calls this through the `forward` field of a `LogEnv`, so `env`
        // is that `LogEnv`, alive for as long as its instance (it is freed after
        // fmi2FreeInstance); the strings come from the FMU and the shim (NUL-terminated).
        let (env, message) = unsafe {
            let env = &*(env as *const LogEnv);
            let message = LogMessage {
                instance: lossy(instance),
                status: Status::from_raw(status),
                category: lossy(category),
                message: lossy(message),
            };
            (env, message)
        };
        env.sink.push(message);
    });
}
