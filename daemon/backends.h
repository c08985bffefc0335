#pragma once
// The one place that knows the backends by name ([camera] backend, [gpio] backend): it builds
// the HAL parts a configuration asks for. A new camera or GPIO backend is added here (and to
// the allowed names in config.cpp); the daemon core only ever sees the roles.
#include <memory>

#include "daemon/config.h"
#include "hal/camera.h"
#include "hal/clock.h"
#include "hal/gpio.h"

namespace posegraph::daemon {

std::unique_ptr<hal::Camera> make_camera(const DaemonConfig& cfg, const hal::Clock& clock);
std::unique_ptr<hal::Gpio> make_gpio(const DaemonConfig& cfg);  // nullptr: backend "none"

}  // namespace posegraph::daemon
