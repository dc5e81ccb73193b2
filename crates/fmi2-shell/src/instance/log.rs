//! Logging of one instance: the log categories of the model descriptions, debug logging on
//! or off by category, and the sink that hands a message to the environment (the front end
//! provides it: the FMI 2.0 sink calls the environment's fmi2CallbackLogger).

/// Result of an instance operation, with its message already logged. The front end turns it
/// into its own status type (the values are those of fmi2Status and fmi3Status).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Done.
    Ok = 0,
    /// Done, with a warning logged.
    Warning = 1,
    /// Not done; the instance may go on (e.g. restore a state and retry).
    Discard = 2,
    /// Not done; the instance is in the Error state or the call was refused.
    Error = 3,
}

/// Log categories of modelDescription.xml, in order.
pub const LOG_CATEGORIES: [&str; 4] = ["logStatusError", "logStatusWarning", "logEvents", "logAll"];

/// Where a logged message goes: (status, category, message). `None`: nowhere.
pub type LogSink = Option<Box<dyn Fn(Status, &str, &str)>>;

/// The logger of one instance: what is switched on, and the sink.
pub struct Log {
    sink: LogSink,
    logging_on: bool,
    categories: [bool; 4],
}

impl Log {
    /// A logger sending to `sink`, with debug logging `logging_on`.
    pub fn new(sink: LogSink, logging_on: bool) -> Self {
        Self {
            sink,
            logging_on,
            categories: [true; 4],
        }
    }

    /// Sends a message to the sink. Errors and warnings are always sent (unless their
    /// category was switched off); other messages only with debug logging on.
    pub fn log(&self, status: Status, category: &str, msg: &str) {
        let cat_i = LOG_CATEGORIES
            .iter()
            .position(|c| *c == category)
            .unwrap_or(3);
        let important = status != Status::Ok;
        let wanted = self.categories[cat_i] && (important || self.logging_on);
        if let Some(sink) = &self.sink
            && wanted
        {
            sink(status, category, msg);
        }
    }

    /// Logs an error and returns `Status::Error`.
    pub fn error(&self, msg: &str) -> Status {
        self.log(Status::Error, "logStatusError", msg);
        Status::Error
    }

    /// Logs a warning and returns `Status::Warning`.
    pub fn warning(&self, msg: &str) -> Status {
        self.log(Status::Warning, "logStatusWarning", msg);
        Status::Warning
    }

    /// Logs why a call is discarded and returns `Status::Discard`.
    pub fn discard(&self, msg: &str) -> Status {
        self.log(Status::Discard, "logStatusWarning", msg);
        Status::Discard
    }

    /// Logs an event message at status OK (debug logging only).
    pub fn event(&self, msg: &str) {
        self.log(Status::Ok, "logEvents", msg);
    }

    /// Debug logging on or off, for `categories` (all when empty); the error names an
    /// unknown category (`func`: the calling function, for the message).
    pub fn set_debug_logging(&mut self, func: &str, on: bool, categories: &[String]) -> Status {
        if categories.is_empty() {
            self.logging_on = on;
            self.categories = [on; 4];
            if !on {
                // Errors stay visible: switching debug logging off must not hide them.
                self.categories[0] = true;
                self.categories[1] = true;
            }
            return Status::Ok;
        }
        for c in categories {
            match LOG_CATEGORIES.iter().position(|x| x == c) {
                Some(i) => self.categories[i] = on,
                None => {
                    return self.error(&format!(
                        "{func}: unknown log category {c:?}; known: {}",
                        LOG_CATEGORIES.join(", ")
                    ));
                }
            }
        }
        self.logging_on = self.logging_on || on;
        Status::Ok
    }
}
