// Reading typed values out of toml++ nodes with messages that name the file, line and field.
#pragma once

#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "loopsmith/model/compensator.hpp"
#include "loopsmith/model/gains.hpp"

namespace loopsmith::io::detail {

/// Parses TOML text; a syntax error becomes InputError(source, line, what).
toml::table parse_toml(std::string_view text, const std::string& source);

int line_of(const toml::node& n);

/// "string", "integer", "float", "array", ... for messages.
std::string type_name(const toml::node& n);

/// A finite number (integer or float) at key; throws InputError naming the key otherwise.
double get_number(const toml::table& t, std::string_view key, const std::string& source,
                  int table_line, const std::string& where);

/// Optional number: `fallback` when the key is absent.
double get_number_or(const toml::table& t, std::string_view key, double fallback,
                     const std::string& source, const std::string& where);

/// An array of finite numbers at key (may be empty when allow_empty).
std::vector<double> get_number_array(const toml::table& t, std::string_view key, const std::string& source,
                                     int table_line, const std::string& where, bool allow_empty);

bool has(const toml::table& t, std::string_view key);

/// Optional `delay_s` of a plant or compensator: a finite number of seconds >= 0, 0 when absent;
/// InputError at its line otherwise.
double get_delay(const toml::table& t, const std::string& source, const std::string& where);

/// A name (of a plant, compensator or joint): a string without control characters, which would
/// cut or garble the tables, CSV and SVG it is printed in (a NUL ends a C string). InputError at
/// its line otherwise.
std::string get_name(const toml::node& n, const std::string& source, const std::string& where);

/// Every key of t must be one of known: an unknown one (a typo, a setting of another version)
/// throws InputError at its line, with the nearest known key when one is within two edits.
void check_keys(const toml::table& t, std::initializer_list<std::string_view> known, const std::string& source,
                const std::string& where);

/// A gain file from its parsed table (io/gain_file.hpp's parse_gain_file without the parse).
model::GainFile gain_file_from_table(const toml::table& root, const std::string& source);

/// A compensator from its table (either form); `where` names it in messages.
model::Compensator compensator_from_table(const toml::table& t, const std::string& source, const std::string& where);

}  // namespace loopsmith::io::detail
