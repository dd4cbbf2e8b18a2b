//! Get and set config fields by dotted name, from one list of fields per config type.

/// `fields()`: every listed field as `(dotted name, value)`.
macro_rules! impl_get {
    ($($name:literal => $($f:ident).+ : $t:ty),+) => {
        /// Every field as `(dotted name, value)`.
        pub fn fields(&self) -> Vec<(&'static str, f64)> {
            // Through the shortest decimal form: an f32 0.3 reads as 0.3, not 0.30000001192...
            vec![$(($name, self.$($f).+.to_string().parse::<f64>().expect("a number"))),+]
        }
    };
}

/// `set(key, value)`: a listed field by dotted name, integers checked as integers.
macro_rules! impl_set {
    ($($name:literal => $($f:ident).+ : $t:ty),+) => {
        /// Sets a field by dotted name; integer fields must get whole, non-negative numbers.
        pub fn set(&mut self, key: &str, value: f64) -> Result<()> {
            match key {
                $($name => {
                    let ok = value.is_finite() && (<$t>::MIN as f64) <= value && value <= (<$t>::MAX as f64)
                        && (stringify!($t) == "f32" || value.fract() == 0.0);
                    if !ok {
                        let msg = if stringify!($t) == "f32" {
                            format!("expected a finite number, got {value}")
                        } else {
                            format!("expected an integer >= 0, got {value} (at most {})", <$t>::MAX)
                        };
                        return Err(config_error(key, msg));
                    }
                    self.$($f).+ = value as $t;
                    Ok(())
                })+
                _ => Err(config_error(key, format!("unknown field; expected one of: {}", [$($name),+].join(", ")))),
            }
        }
    };
}
