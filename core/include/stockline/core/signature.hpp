#pragma once
// The signature of a resumable run's history file: the resolved config entries (key path, value text) that
// identify what the history belongs to (core::Config::resolved()). A history is resumed only when its
// signature matches the current one; signature_difference() names the first entry that does not, for the
// refusal message. calibrate/ and design/ histories both use it.
#include <string>
#include <utility>
#include <vector>

namespace stockline::core {

using Signature = std::vector<std::pair<std::string, std::string>>;

// The first difference between the stored and the current signature, "" when they match: a stored key
// whose value differs or that is absent now, then a current key absent in the stored one. A current key
// listed in `current_defaults` (a value taken from its default) may be absent in the stored signature, so
// that a history written before the key existed still resumes while the key keeps its default.
std::string signature_difference(const Signature& stored, const Signature& current,
                                 const std::vector<std::string>& current_defaults = {});

}  // namespace stockline::core
