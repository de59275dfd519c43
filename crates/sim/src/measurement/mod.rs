//! Model against measurement (issue 8): campaigns, comparison, diagnosis, fitting.
