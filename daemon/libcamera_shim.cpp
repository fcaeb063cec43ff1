/*
 * libcamera_shim.cpp: libcamera behind a C ABI (libcamera_shim.h), the
 * only C++ in the daemon. Built when pkg-config finds libcamera; written to
 * the API that Debian's 0.0.3 and later releases share: one process-wide
 * CameraManager (libcamera allows one at a time; counted references), one
 * Viewfinder stream, buffers from a FrameBufferAllocator allocated once,
 * one Request per buffer (its cookie is the buffer index), recycled with
 * Request::reuse(ReuseBuffers). Requests complete on libcamera's thread:
 * onComplete only queues them and bumps an eventfd, so every ABI entry
 * runs on the caller's thread. A camera unplugged (Camera::disconnected)
 * makes next() say -ENODEV.
 *
 * Nothing thrown crosses the ABI: every entry catches and answers -EIO
 * with the exception's text in the error message.
 */
#include "libcamera_shim.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <sys/eventfd.h>
#include <sys/mman.h>
#include <unistd.h>

#include <libcamera/libcamera.h>

using namespace libcamera;

namespace {

/* ---- the camera manager, shared ------------------------------------------------- */

std::mutex manager_lock;
std::unique_ptr<CameraManager> manager;
int manager_users = 0;

int manager_get(std::string &err)
{
    std::lock_guard<std::mutex> hold(manager_lock);
    if (!manager) {
        /* libcamera logs INFO and WARN to stderr by default; the daemon has
         * its own log and the shim's messages say what failed. Its logger
         * reads LIBCAMERA_LOG_LEVELS when first made (with the manager):
         * errors only, unless the user set it (e.g. "*:INFO"). */
        setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);
        manager = std::make_unique<CameraManager>();
        int rc = manager->start();
        if (rc < 0) {
            manager.reset();
            err = std::string("libcamera's camera manager did not start: ") + std::strerror(-rc);
            return rc;
        }
    }
    manager_users++;
    return 0;
}

void manager_put()
{
    std::lock_guard<std::mutex> hold(manager_lock);
    if (--manager_users == 0) {
        manager->stop();
        manager.reset();
    }
}

/* ---- formats -------------------------------------------------------------------------- */

PixelFormat pixel_format(int f)
{
    switch (f) {
    case CAP_FMT_GREY: return formats::R8;
    case CAP_FMT_YUYV: return formats::YUYV;
    case CAP_FMT_NV12: return formats::NV12;
    case CAP_FMT_MJPEG: return formats::MJPEG;
    default: return PixelFormat();
    }
}

int cap_format(const PixelFormat &p)
{
    for (int f = 0; f < CAP_FMT_COUNT; f++)
        if (pixel_format(f) == p)
            return f;
    return -1;
}

} // namespace

/* ---- the camera ------------------------------------------------------------------------- */

struct lcs_camera {
    std::shared_ptr<Camera> cam;
    bool acquired = false, started = false, manager_ref = false, connected = false;
    std::unique_ptr<CameraConfiguration> config;
    Stream *stream = nullptr;
    std::unique_ptr<FrameBufferAllocator> alloc;
    std::vector<std::unique_ptr<Request>> requests;
    struct Map {
        void *base = MAP_FAILED;
        size_t len = 0;
        const uint8_t *data = nullptr; /* plane 0 */
        size_t plane_len = 0;
    };
    std::vector<Map> maps;
    std::vector<bool> lent;
    int efd = -1;
    std::string err;

    std::mutex lock; /* what libcamera's thread touches: */
    std::deque<Request *> done;
    bool disconnected = false;

    void wake()
    {
        uint64_t one = 1;
        (void)!write(efd, &one, sizeof(one));
    }
    void drain()
    {
        uint64_t v;
        (void)!read(efd, &v, sizeof(v));
    }
    /* libcamera's thread. */
    void onComplete(Request *r)
    {
        if (r->status() == Request::RequestCancelled)
            return; /* stop() cancels what is queued; those are ours again */
        std::lock_guard<std::mutex> hold(lock);
        done.push_back(r);
        wake();
    }
    void onDisconnect()
    {
        std::lock_guard<std::mutex> hold(lock);
        disconnected = true;
        wake();
    }
};

namespace {

int fail(lcs_camera_t *c, int rc, const std::string &msg)
{
    c->err = msg;
    return rc;
}

void teardown(lcs_camera_t *c)
{
    if (c->started && c->cam)
        c->cam->stop();
    c->started = false;
    if (c->connected) {
        c->cam->requestCompleted.disconnect(c);
        c->cam->disconnected.disconnect(c);
    }
    for (auto &m : c->maps)
        if (m.base != MAP_FAILED)
            munmap(m.base, m.len);
    c->maps.clear();
    c->requests.clear(); /* before the buffers they point to */
    c->alloc.reset();
    c->config.reset();
    if (c->acquired)
        c->cam->release();
    c->cam.reset();
    if (c->efd >= 0)
        close(c->efd);
    if (c->manager_ref)
        manager_put();
}

std::string camera_list()
{
    std::string s;
    for (const auto &cam : manager->cameras())
        s += (s.empty() ? "" : ", ") + cam->id();
    return s.empty() ? "none" : s;
}

int choose_format(lcs_camera_t *c, StreamConfiguration &sc, int want, std::string &msg)
{
    static const int preference[] = {CAP_FMT_GREY, CAP_FMT_YUYV, CAP_FMT_NV12, CAP_FMT_MJPEG};
    std::vector<PixelFormat> offered = sc.formats().pixelformats();
    std::string list;
    auto has = [&](int f) {
        for (const auto &p : offered)
            if (p == pixel_format(f))
                return true;
        return false;
    };
    for (const auto &p : offered)
        list += (list.empty() ? "" : " ") + p.toString();
    if (list.empty())
        list = "nothing";
    if (want >= 0) {
        if (want >= CAP_FMT_COUNT || !has(want)) {
            msg = "camera " + c->cam->id() + " does not offer " +
                  (want < CAP_FMT_COUNT ? pixel_format(want).toString() : "that format") +
                  " (it offers: " + list + ")";
            return -ENOTSUP;
        }
        return want;
    }
    for (int f : preference)
        if (has(f))
            return f;
    msg = "camera " + c->cam->id() + " offers none of R8, YUYV, NV12, MJPEG (it offers: " + list +
          ")";
    return -ENOTSUP;
}

int open_camera(lcs_camera_t *c, cap_info_t *info, const char *id, int width, int height,
                int format, int buffers)
{
    std::string msg;
    int rc = manager_get(msg);
    if (rc < 0)
        return fail(c, rc, msg);
    c->manager_ref = true;
    if (manager->cameras().empty())
        return fail(c, -ENODEV, "libcamera found no camera");
    if (id && *id) {
        c->cam = manager->get(id);
        if (!c->cam)
            return fail(c, -ENODEV, std::string("libcamera found no camera with id ") + id +
                                        " (it has: " + camera_list() + ")");
    } else {
        c->cam = manager->cameras()[0];
    }
    if (c->cam->acquire() < 0)
        return fail(c, -EBUSY, "camera " + c->cam->id() + " is in use by another program");
    c->acquired = true;

    std::vector<StreamRole> roles{StreamRole::Viewfinder};
    c->config = c->cam->generateConfiguration(roles);
    if (!c->config || c->config->size() != 1)
        return fail(c, -ENOTSUP, "camera " + c->cam->id() + " has no viewfinder stream");
    StreamConfiguration &sc = c->config->at(0);
    int f = choose_format(c, sc, format, msg);
    if (f < 0)
        return fail(c, f, msg);
    sc.pixelFormat = pixel_format(f);
    if (width > 0 && height > 0)
        sc.size = Size((unsigned)width, (unsigned)height);
    if (buffers > 0)
        sc.bufferCount = (unsigned)buffers;
    if (c->config->validate() == CameraConfiguration::Invalid)
        return fail(c, -EINVAL, "camera " + c->cam->id() + " refused the configuration " +
                                    sc.toString());
    f = cap_format(sc.pixelFormat); /* validate() may have adjusted it */
    if (f < 0)
        return fail(c, -ENOTSUP, "camera " + c->cam->id() + " switched to " +
                                     sc.pixelFormat.toString() + ", which we do not take");
    rc = c->cam->configure(c->config.get());
    if (rc < 0)
        return fail(c, rc, "configuring camera " + c->cam->id() + " as " + sc.toString() + ": " +
                               std::strerror(-rc));
    int bpp = cap_format_bpp((cap_format_t)f);
    if (sc.size.width == 0 || sc.size.height == 0 || sc.size.width > 32767 ||
        sc.size.height > 32767 || (bpp > 0 && sc.stride < sc.size.width * (unsigned)bpp))
        return fail(c, -EPROTO, "camera " + c->cam->id() + " configured " + sc.toString() +
                                    " with stride " + std::to_string(sc.stride));
    c->stream = sc.stream();

    c->alloc = std::make_unique<FrameBufferAllocator>(c->cam);
    rc = c->alloc->allocate(c->stream);
    if (rc < 0)
        return fail(c, rc, "allocating buffers for camera " + c->cam->id() + ": " +
                               std::strerror(-rc));
    const auto &bufs = c->alloc->buffers(c->stream);
    if (bufs.empty() || bufs.size() > 32)
        return fail(c, -EPROTO, "camera " + c->cam->id() + " gave " +
                                    std::to_string(bufs.size()) + " buffers");
    c->maps.resize(bufs.size());
    c->lent.assign(bufs.size(), false);
    for (size_t i = 0; i < bufs.size(); i++) {
        const FrameBuffer::Plane &p = bufs[i]->planes()[0];
        size_t off = p.offset == FrameBuffer::Plane::kInvalidOffset ? 0 : p.offset;
        std::unique_ptr<Request> r = c->cam->createRequest(i);
        if (!r || r->addBuffer(c->stream, bufs[i].get()) < 0)
            return fail(c, -ENOMEM, "making a request for camera " + c->cam->id());
        c->requests.push_back(std::move(r));
        c->maps[i].len = off + p.length;
        c->maps[i].base = mmap(nullptr, c->maps[i].len, PROT_READ, MAP_SHARED, p.fd.get(), 0);
        if (c->maps[i].base == MAP_FAILED)
            return fail(c, -errno, "mapping buffer " + std::to_string(i) + " of camera " +
                                       c->cam->id() + ": " + std::strerror(errno));
        c->maps[i].data = static_cast<const uint8_t *>(c->maps[i].base) + off;
        c->maps[i].plane_len = p.length;
    }
    c->efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (c->efd < 0)
        return fail(c, -errno, std::string("eventfd: ") + std::strerror(errno));
    c->cam->requestCompleted.connect(c, &lcs_camera::onComplete);
    c->cam->disconnected.connect(c, &lcs_camera::onDisconnect);
    c->connected = true;

    std::snprintf(info->driver, sizeof(info->driver), "libcamera");
    std::snprintf(info->path, sizeof(info->path), "%s", c->cam->id().c_str());
    auto model = c->cam->properties().get(properties::Model);
    std::snprintf(info->card, sizeof(info->card), "%s", model ? model->c_str() : "camera");
    info->width = (int)sc.size.width;
    info->height = (int)sc.size.height;
    info->format = (cap_format_t)f;
    info->bytesperline = bpp > 0 ? sc.stride : 0;
    info->sizeimage = sc.frameSize;
    info->buffers = (int)bufs.size();
    info->multiplanar = 0;
    return 0;
}

/* ---- the ABI ---------------------------------------------------------------------------- */

int shim_open(lcs_camera_t **out, cap_info_t *info, const char *id, int width, int height,
              int format, int buffers)
{
    lcs_camera_t *c = nullptr;
    *out = nullptr;
    try {
        c = new lcs_camera_t();
        int rc = open_camera(c, info, id, width, height, format, buffers);
        if (rc < 0) {
            std::snprintf(info->error, sizeof(info->error), "%s", c->err.c_str());
            teardown(c);
            delete c;
            return rc;
        }
        *out = c;
        return 0;
    } catch (const std::exception &e) {
        std::snprintf(info->error, sizeof(info->error), "libcamera: %s", e.what());
    } catch (...) {
        std::snprintf(info->error, sizeof(info->error), "libcamera: unknown exception");
    }
    if (c) {
        teardown(c);
        delete c;
    }
    return -EIO;
}

/* Reuses a request's buffers and queues it again; 0 or fail()'s code. */
int requeue_request(lcs_camera_t *c, Request *r)
{
    r->reuse(Request::ReuseBuffers);
    int rc = c->cam->queueRequest(r);
    if (rc < 0)
        return fail(c, rc, "queueing a request on camera " + c->cam->id() + ": " +
                               std::strerror(-rc));
    return 0;
}

int shim_start(lcs_camera_t *c)
{
    try {
        if (c->started)
            return 0;
        int rc = c->cam->start();
        if (rc < 0)
            return fail(c, rc, "starting camera " + c->cam->id() + ": " + std::strerror(-rc));
        c->started = true;
        for (size_t i = 0; i < c->requests.size(); i++) {
            c->lent[i] = false;
            rc = requeue_request(c, c->requests[i].get());
            if (rc < 0)
                return rc;
        }
        return 0;
    } catch (const std::exception &e) {
        return fail(c, -EIO, e.what());
    }
}

int shim_fd(lcs_camera_t *c)
{
    return c->efd;
}

int shim_next(lcs_camera_t *c, lcs_frame_t *f)
{
    Request *r;
    {
        std::lock_guard<std::mutex> hold(c->lock);
        if (c->disconnected)
            return fail(c, -ENODEV, "camera " + c->cam->id() + " was disconnected");
        if (c->done.empty()) {
            c->drain();
            return -EAGAIN;
        }
        r = c->done.front();
        c->done.pop_front();
        if (c->done.empty())
            c->drain();
    }
    size_t i = (size_t)r->cookie();
    if (i >= c->maps.size())
        return fail(c, -EPROTO, "a request completed with cookie " + std::to_string(i));
    FrameBuffer *b = r->findBuffer(c->stream);
    const FrameMetadata &md = b->metadata();
    size_t used = md.planes().size() > 0 ? md.planes()[0].bytesused : 0;
    f->data = c->maps[i].data;
    f->bytes = used < c->maps[i].plane_len ? used : c->maps[i].plane_len;
    f->sequence = md.sequence;
    f->timestamp_us = md.timestamp / 1000u;
    f->index = (int)i;
    f->error = r->status() != Request::RequestComplete || md.status != FrameMetadata::FrameSuccess ||
               used > c->maps[i].plane_len;
    c->lent[i] = true;
    return 0;
}

int shim_requeue(lcs_camera_t *c, int index)
{
    if (index < 0 || (size_t)index >= c->lent.size() || !c->lent[(size_t)index])
        return fail(c, -EINVAL, "requeue of buffer " + std::to_string(index) +
                                    ", which is not the caller's");
    c->lent[(size_t)index] = false;
    if (!c->started)
        return 0;
    try {
        return requeue_request(c, c->requests[(size_t)index].get());
    } catch (const std::exception &e) {
        return fail(c, -EIO, e.what());
    }
}

int shim_stop(lcs_camera_t *c)
{
    try {
        if (!c->started)
            return 0;
        int rc = c->cam->stop(); /* cancels what is queued; waits for it */
        c->started = false;
        std::lock_guard<std::mutex> hold(c->lock);
        c->done.clear();
        c->drain();
        c->lent.assign(c->lent.size(), false);
        return rc < 0 ? fail(c, rc, "stopping camera " + c->cam->id() + ": " + std::strerror(-rc))
                      : 0;
    } catch (const std::exception &e) {
        return fail(c, -EIO, e.what());
    }
}

void shim_close(lcs_camera_t *c)
{
    if (!c)
        return;
    try {
        teardown(c);
    } catch (...) {
    }
    delete c;
}

const char *shim_error(const lcs_camera_t *c)
{
    return c ? c->err.c_str() : "";
}

int shim_list(char *buf, size_t size)
{
    try {
        std::string msg, ids;
        int rc = manager_get(msg);
        if (rc < 0) {
            std::snprintf(buf, size, "%s", msg.c_str());
            return rc;
        }
        int n = 0;
        for (const auto &cam : manager->cameras()) {
            ids += cam->id() + "\n";
            n++;
        }
        manager_put();
        std::snprintf(buf, size, "%s", ids.c_str());
        return n;
    } catch (const std::exception &e) {
        std::snprintf(buf, size, "libcamera: %s", e.what());
        return -EIO;
    }
}

} // namespace

extern "C" const struct lcs_api lcs_libcamera = {
    shim_open, shim_start, shim_fd,    shim_next, shim_requeue,
    shim_stop, shim_close, shim_error, shim_list,
};
