#pragma once
// The camera through libcamera. No libcamera type appears here.
//
// start(cfg) picks the camera with id cfg.id (or the first one), configures a Viewfinder
// stream of cfg.width x cfg.height in cfg.format if offered, else YUV420, NV12, RGB888 or
// BGR888 (Frame.view says which: libcamera RGB888 is B,G,R in memory, i.e. BGR24), asks for
// cfg.fps through FrameDurationLimits where the camera supports it, maps every buffer once and
// queues all requests. NoCamera ("no camera found", or the id is absent); Error when the camera
// is busy or cannot deliver the size or a readable format.
//
// Streaming: libcamera's thread only moves completed requests into a fixed queue; next_frame()
// takes them from there (Timeout after the wait). release() re-queues the frame's request, so
// a frame not released is a buffer the camera cannot fill; with every buffer held next_frame()
// returns Error at once. A removed camera or a cancelled request gives Disconnected: stop()
// and start() again. Frame timestamps are libcamera's (CLOCK_MONOTONIC, as SystemClock).
//
// Threading: start/stop/next_frame from one thread; release() and message() from any thread.
// stop() may be called repeatedly and in any state; it invalidates frames still held. The
// destructor stops. libcamera allows one CameraManager per process: every instance shares one.
#include <memory>

#include "hal/camera.h"

namespace posegraph::hal {

std::unique_ptr<Camera> make_libcamera_camera();

// False when posegraph was built without libcamera (start() then returns NoCamera).
bool libcamera_supported();

}  // namespace posegraph::hal
