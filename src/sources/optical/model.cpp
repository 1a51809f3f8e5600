// The desktop's event detector (double, psi a plain unwrapped value), instantiated once.
#include "spinroll/sources/optical/model.hpp"

namespace spinroll {

template class BasicOpticalEventDetector<double>;

}  // namespace spinroll
