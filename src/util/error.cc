#include "util/error.h"

namespace sg3d {

InternalError::InternalError(const char* file, int line, const std::string& message)
    : std::logic_error(detail::Concat(file, ":", line, ": ", message)) {}

}  // namespace sg3d
