//! The names every expansion of a plant gives its items (the plant's struct, its
//! parameters, its state and input names, the module of its bodies), in one place that
//! the parser's check of colliding names and the emitter both read.

use proc_macro2::Ident;
use quote::format_ident;

/// Every item `plant!` defines for the plant `plant`, by name, with what it is: the
/// plant's struct, its parameters, its state and input names, and the module of its
/// bodies. (The emitters below name them the same way; the names are checked distinct
/// across an invocation before anything is emitted.)
pub fn generated_items(plant: &Ident) -> [(String, &'static str); 5] {
    [
        (plant.to_string(), "the plant's struct"),
        (format!("{plant}Params"), "the parameters struct"),
        (format!("{plant}States"), "the struct of state names"),
        (format!("{plant}Inputs"), "the struct of input names"),
        (
            module_name(plant).to_string(),
            "the module of the equations",
        ),
    ]
}

/// The module of a plant's bodies: `cart_pole_equations` for `CartPole`.
pub(crate) fn module_name(plant: &Ident) -> Ident {
    format_ident!("{}_equations", snake_case(&plant.to_string()))
}

/// A type name in snake case: `cart_pole` for `CartPole`.
pub(crate) fn snake_case(name: &str) -> String {
    let mut snake = String::new();
    let mut previous_lower = false;
    for ch in name.chars() {
        if ch.is_uppercase() && previous_lower {
            snake.push('_');
        }
        previous_lower = ch.is_lowercase() || ch.is_ascii_digit();
        snake.extend(ch.to_lowercase());
    }
    snake.trim_start_matches('_').to_string()
}
