//! The log categories an FMU declares in `<LogCategories>`, and the filter that
//! `fmi2SetDebugLogging` sets over them.
//!
//! Messages of a call that did not do what was asked (`fmi2Discard`, `fmi2Error`, `fmi2Fatal`)
//! always reach the master's logger: a host must be able to see why, even with logging off
//! (fmpy instantiates with logging off by default). Everything else (warnings, the model's
//! messages) goes out only when logging is on and its category is enabled.

use crate::ffi::Status;
use crate::model::LogSink;

/// Name and description of each category, in the order `modelDescription.xml` lists them.
pub(crate) const CATEGORIES: [(&str, &str); 3] = [
    ("logStatusError", "Errors: why a call returned fmi2Error"),
    (
        "logStatusWarning",
        "Warnings: what a call accepted with fmi2Warning",
    ),
    ("logModel", "Messages of the model"),
];

/// Which categories are enabled (one flag per [`CATEGORIES`] entry).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Filter([bool; CATEGORIES.len()]);

impl Filter {
    fn all(on: bool) -> Filter {
        Filter([on; CATEGORIES.len()])
    }

    fn passes(self, status: Status, category: &str) -> bool {
        status >= Status::Discard
            || CATEGORIES
                .iter()
                .zip(self.0)
                .any(|((name, _), on)| on && *name == category)
    }
}

/// The master's sink behind the category filter.
pub(crate) struct Logger {
    sink: Box<dyn LogSink>,
    filter: Filter,
}

impl Logger {
    /// A logger with every category on (`logging_on`) or off.
    pub(crate) fn new(sink: Box<dyn LogSink>, logging_on: bool) -> Logger {
        Logger {
            sink,
            filter: Filter::all(logging_on),
        }
    }

    /// `fmi2SetDebugLogging`: off, all categories (an empty list) or exactly those listed. An
    /// undeclared name is an error and leaves the filter as it was.
    pub(crate) fn set(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        if !on || categories.is_empty() {
            self.filter = Filter::all(on);
            return Ok(());
        }
        let mut filter = Filter::all(false);
        for name in categories {
            let k = CATEGORIES
                .iter()
                .position(|(c, _)| c == name)
                .ok_or_else(|| {
                    let declared: Vec<&str> = CATEGORIES.iter().map(|(c, _)| *c).collect();
                    format!(
                        "log category \"{name}\" is not declared (declared: {})",
                        declared.join(", ")
                    )
                })?;
            filter.0[k] = true;
        }
        self.filter = filter;
        Ok(())
    }
}

impl LogSink for Logger {
    fn log(&self, status: Status, category: &str, message: &str) {
        if self.filter.passes(status, category) {
            self.sink.log(status, category, message);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use super::*;

    struct Keep(Arc<Mutex<Vec<String>>>);
    impl LogSink for Keep {
        fn log(&self, _status: Status, category: &str, _message: &str) {
            self.0.lock().unwrap().push(category.to_owned());
        }
    }

    fn send_all(logger: &Logger) {
        logger.log(Status::Error, "logStatusError", "e");
        logger.log(Status::Warning, "logStatusWarning", "w");
        logger.log(Status::Ok, "logModel", "m");
    }

    #[test]
    fn errors_always_pass_and_the_rest_follows_the_categories() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let mut logger = Logger::new(Box::new(Keep(Arc::clone(&seen))), false);
        send_all(&logger);
        assert_eq!(*seen.lock().unwrap(), ["logStatusError"]);
        seen.lock().unwrap().clear();
        logger.set(true, &["logModel"]).unwrap();
        send_all(&logger);
        assert_eq!(*seen.lock().unwrap(), ["logStatusError", "logModel"]);
        seen.lock().unwrap().clear();
        logger.set(true, &[]).unwrap();
        send_all(&logger);
        assert_eq!(seen.lock().unwrap().len(), 3);
        let e = logger.set(true, &["logEvents"]).unwrap_err();
        assert!(e.contains("\"logEvents\" is not declared"), "{e}");
    }
}
