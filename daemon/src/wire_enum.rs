//! `wire_enum!`: one declaration for a fieldless enum carried on a wire (the bus, the
//! Sabertooth protocols) as an integer.
//!
//! Each variant is written once, with its wire value and, optionally, its name for logs and
//! tools; the macro derives from that one list:
//!
//! - the enum itself, `#[repr(<int>)]`, each variant's discriminant its wire value (so
//!   `variant as <int>` is the wire value);
//! - `ALL`: every variant, in declaration order;
//! - the decoder named after `decode` (`fn <decode>(<int>) -> Option<Self>`), `None` for a value
//!   no variant has;
//! - if `encode` is given, `fn <encode>(self) -> <int>`;
//! - if every variant has `=> "name"`, `fn name(self) -> &'static str`.
//!
//! ```ignore
//! wire_enum! {
//!     /// What a Set changes.
//!     #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
//!     pub enum SetKind: u8, decode from_bits, encode bits {
//!         Value = 0x00 => "value",
//!         KeepAlive = 0x10 => "keep-alive",
//!     }
//! }
//! ```
//!
//! Hand-written tables kept the variant list, the decoder and the names in three places that
//! had to be kept in step; here a variant missing from `ALL` or from `name` cannot be written.

/// See the [module documentation](self).
macro_rules! wire_enum {
    // Every variant named.
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident : $repr:ident, decode $from:ident $(, encode $to:ident)? {
            $( $(#[$vmeta:meta])* $variant:ident = $value:expr => $text:literal ),+ $(,)?
        }
    ) => {
        wire_enum!(@enum [$(#[$meta])*] $vis $name $repr $from [$($to)?]
            { $( [$(#[$vmeta])*] $variant = $value ),+ });

        impl $name {
            /// Name for logs, tools and reports.
            pub fn name(self) -> &'static str {
                match self {
                    $( $name::$variant => $text, )+
                }
            }
        }
    };
    // No names.
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident : $repr:ident, decode $from:ident $(, encode $to:ident)? {
            $( $(#[$vmeta:meta])* $variant:ident = $value:expr ),+ $(,)?
        }
    ) => {
        wire_enum!(@enum [$(#[$meta])*] $vis $name $repr $from [$($to)?]
            { $( [$(#[$vmeta])*] $variant = $value ),+ });
    };
    (@enum [$(#[$meta:meta])*] $vis:vis $name:ident $repr:ident $from:ident [$($to:ident)?]
        { $( [$(#[$vmeta:meta])*] $variant:ident = $value:expr ),+ }
    ) => {
        $(#[$meta])*
        #[repr($repr)]
        $vis enum $name {
            $( $(#[$vmeta])* $variant = $value, )+
        }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: [$name; [$(stringify!($variant)),+].len()] = [$($name::$variant),+];

            /// The variant whose wire value is `value`, `None` if there is none.
            pub fn $from(value: $repr) -> Option<$name> {
                Self::ALL.into_iter().find(|v| *v as $repr == value)
            }

            $(
                /// The wire value.
                pub fn $to(self) -> $repr {
                    self as $repr
                }
            )?
        }
    };
}

#[cfg(test)]
mod tests {
    wire_enum! {
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        enum Named: u8, decode from_byte, encode byte {
            A = b'a' => "alpha",
            B = 0x10 => "bravo",
            C = 7 => "charlie",
        }
    }

    wire_enum! {
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        enum Signed: i32, decode from_i32 {
            Minus = -1,
            Zero = 0,
        }
    }

    #[test]
    fn all_lists_every_variant_in_order() {
        assert_eq!(Named::ALL, [Named::A, Named::B, Named::C]);
        assert_eq!(Signed::ALL, [Signed::Minus, Signed::Zero]);
    }

    #[test]
    fn decode_inverts_encode_and_refuses_unknown_values() {
        for v in Named::ALL {
            assert_eq!(Named::from_byte(v.byte()), Some(v));
        }
        assert_eq!(Named::from_byte(b'a'), Some(Named::A));
        assert_eq!(Named::from_byte(8), None);
        assert_eq!(Signed::from_i32(-1), Some(Signed::Minus));
        assert_eq!(Signed::from_i32(1), None);
    }

    #[test]
    fn names_follow_the_declaration() {
        let names: Vec<_> = Named::ALL.into_iter().map(Named::name).collect();
        assert_eq!(names, ["alpha", "bravo", "charlie"]);
    }
}
