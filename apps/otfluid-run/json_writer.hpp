// JSON objects for summary.json and `otfluid-run solve --json`: keys in insertion order, one per line,
// numbers in shortest round-trip form, strings quoted by otfluid::quoted_string after any byte that is not
// part of valid UTF-8 (a folder name can hold any byte; JSON text cannot) is replaced by U+FFFD.
#pragma once

#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/format.hpp"

namespace otfluid_run {

// `text` with each byte that does not belong to a well-formed UTF-8 sequence (RFC 3629: no overlong forms,
// no surrogates, nothing above U+10FFFF) replaced by U+FFFD, the replacement character.
inline std::string valid_utf8(std::string_view text) {
    std::string out;
    out.reserve(text.size());
    const auto byte = [&](std::size_t k) { return k < text.size() ? static_cast<unsigned char>(text[k]) : 0u; };
    const auto continuation = [&](std::size_t k) { return (byte(k) & 0xC0u) == 0x80u; };
    for (std::size_t k = 0; k < text.size();) {
        const unsigned char b = byte(k);
        std::size_t length = 0;
        if (b < 0x80u) length = 1;
        else if (b >= 0xC2u && b <= 0xDFu) length = continuation(k + 1) ? 2 : 0;
        else if (b >= 0xE0u && b <= 0xEFu) {
            const unsigned char c = byte(k + 1);
            const bool second = (b == 0xE0u ? c >= 0xA0u : b == 0xEDu ? c < 0xA0u : true) && continuation(k + 1);
            length = second && continuation(k + 2) ? 3 : 0;
        } else if (b >= 0xF0u && b <= 0xF4u) {
            const unsigned char c = byte(k + 1);
            const bool second = (b == 0xF0u ? c >= 0x90u : b == 0xF4u ? c < 0x90u : true) && continuation(k + 1);
            length = second && continuation(k + 2) && continuation(k + 3) ? 4 : 0;
        }
        if (length == 0) {
            out += "\xEF\xBF\xBD";
            ++k;
        } else {
            out.append(text.substr(k, length));
            k += length;
        }
    }
    return out;
}

class JsonObject {
public:
    JsonObject& raw(std::string_view key, std::string json) {
        fields_.push_back({std::string(key), std::move(json), -1});
        return *this;
    }
    JsonObject& string(std::string_view key, std::string_view text) {
        return raw(key, otfluid::quoted_string(valid_utf8(text)));
    }
    // A non-finite number has no JSON form: it is written null.
    JsonObject& number(std::string_view key, double value) {
        return raw(key, std::isfinite(value) ? otfluid::format_double(value) : "null");
    }
    JsonObject& integer(std::string_view key, long value) { return raw(key, std::to_string(value)); }
    JsonObject& boolean(std::string_view key, bool value) { return raw(key, value ? "true" : "false"); }
    JsonObject& null(std::string_view key) { return raw(key, "null"); }
    JsonObject& object(std::string_view key, JsonObject value) {
        children_.push_back(std::move(value));
        fields_.push_back({std::string(key), "", static_cast<int>(children_.size()) - 1});
        return *this;
    }
    JsonObject& strings(std::string_view key, const std::vector<std::string>& values) {
        std::string list = "[";
        for (std::size_t k = 0; k < values.size(); ++k)
            list += (k > 0 ? ", " : "") + otfluid::quoted_string(valid_utf8(values[k]));
        return raw(key, list + "]");
    }

    // The object, nested `depth` levels deep (two spaces a level), without a trailing newline.
    std::string text(int depth = 0) const {
        const std::string inner(2 * static_cast<std::size_t>(depth + 1), ' ');
        std::string out = "{\n";
        for (std::size_t k = 0; k < fields_.size(); ++k) {
            const Field& f = fields_[k];
            out += inner + otfluid::quoted_string(valid_utf8(f.key)) + ": " +
                   (f.child >= 0 ? children_[static_cast<std::size_t>(f.child)].text(depth + 1) : f.json) +
                   (k + 1 < fields_.size() ? ",\n" : "\n");
        }
        return out + std::string(2 * static_cast<std::size_t>(depth), ' ') + "}";
    }

private:
    struct Field {
        std::string key;
        std::string json;   // the value, unless it is a nested object
        int child = -1;     // index into children_ for a nested object
    };
    std::vector<Field> fields_;
    std::vector<JsonObject> children_;
};

}  // namespace otfluid_run
