/*
 * srl_bridge: a TORCS 1.3.7 robot that hands the car to a Python client, in strict lockstep.
 *
 * Copyright (C) 2026 the torchrl-srl authors.
 * SPDX-License-Identifier: GPL-2.0-or-later
 *
 * This program is free software; you can redistribute it and/or modify it under the terms of the
 * GNU General Public License as published by the Free Software Foundation; either version 2 of the
 * License, or (at your option) any later version. See LICENSE in this folder.
 *
 * Configuration comes from the environment of torcs-bin (set by torchrl_srl.envs.torcs):
 *   SRL_BRIDGE_ADDR        "127.0.0.1:PORT" of the client's UDP socket (loopback only)
 *   SRL_BRIDGE_TOKEN       the launch's random token (hex), sent back in each race's HELLO
 *   SRL_BRIDGE_EPISODE     episode id of the next race; updated here when the client ends a race
 *   SRL_BRIDGE_FRAME_SKIP  robot periods (0.02 s) per env step
 *   SRL_BRIDGE_WATCHDOG_S  seconds without a reply after which the bridge exits TORCS
 *   SRL_BRIDGE_TRACK_ANGLES comma-separated range finder angles, degrees, + to the left
 *   SRL_BRIDGE_LOOKAHEAD   comma-separated distances (m) at which curvature ahead is reported
 *   SRL_BRIDGE_RANGE_M     range finder range
 *   SRL_BRIDGE_PIXELS      side of the square camera image (0: none, console mode)
 *
 * With pixels (GUI TORCS, see camera_take_over), the bridge takes over the race engine's pacing:
 * it switches the engine to its movie-capture display mode with a frame interval the race never
 * reaches, so the engine runs simulation steps back to back and never renders by itself; the
 * bridge renders the driver's view itself, in drive(), just before each observation is sent, and
 * reads it from the back buffer. The image is therefore of exactly the state the sensors describe.
 *
 * TORCS unloads and reloads this module for every race of an event, so nothing here outlives a
 * race except the process environment (which is how the next episode id is handed on).
 */
#include <GL/gl.h>
#include <arpa/inet.h>
#include <dlfcn.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <car.h>
#include <raceman.h>
#include <robot.h>
#include <robottools.h>
#include <tgf.h>
#include <track.h>

#include "protocol.h"

namespace {

const char *const kModuleName = "srl_bridge";

struct Config {
  sockaddr_in peer;
  uint8_t token[SRL_TOKEN_BYTES];
  uint32_t episode;
  int frame_skip;
  int watchdog_ms;
  int n_track;
  float track_angle_rad[SRL_MAX_TRACK];
  int n_lookahead;
  float lookahead_m[SRL_MAX_LOOKAHEAD];
  float range_m;
  int pixels;
};

/* GL and TORCS entry points the camera needs, looked up in the running torcs-bin (console mode
 * needs none of them, so the module links against no GL library). */
struct Camera {
  tRmInfo *engine = nullptr;
  void (*read_buffer)(GLenum) = nullptr;
  void (*pixel_store)(GLenum, GLint) = nullptr;
  void (*read_pixels)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void *) = nullptr;
  void (*screen_size)(int *, int *, int *, int *) = nullptr;
  void (*timer_func)(unsigned int, void (*)(int), int) = nullptr;
  bool taken_over = false;
};

struct Bridge {
  Config cfg;
  int sock = -1;
  tTrack *track = nullptr;
  bool started = false;  // the first OBS of the episode has been sent
  bool ending = false;   // the client asked to end the race; keep flagging it until TORCS does
  uint32_t step = 0;
  int periods_left = 0;  // robot periods until the next OBS
  float steer = 0.f, accel = 0.f, brake = 0.f;
  double start_time = 0.0;
  float last_dist_from_start = 0.f;
  double dist_raced = 0.0;
  bool lap_reported = false;
  Camera camera;
};

Bridge *bridge = nullptr;

[[noreturn]] void fail(const char *what) {
  fprintf(stderr, "srl_bridge: %s\n", what);
  fflush(stderr);
  _exit(3);
}

int parse_list(const char *text, float *out, int max_n, float scale) {
  int n = 0;
  const char *p = text;
  while (p && *p && n < max_n) {
    char *end = nullptr;
    out[n++] = strtof(p, &end) * scale;
    if (end == p) fail("bad number list in the environment");
    p = (*end == ',') ? end + 1 : nullptr;
  }
  return n;
}

const char *need_env(const char *name) {
  const char *value = getenv(name);
  if (!value || !*value) {
    fprintf(stderr, "srl_bridge: environment variable %s is not set\n", name);
    fail("misconfigured (start TORCS through torchrl_srl.envs.TorcsEnv)");
  }
  return value;
}

void read_config(Config *cfg) {
  memset(cfg, 0, sizeof(*cfg));
  const char *addr = need_env("SRL_BRIDGE_ADDR");
  char host[64];
  unsigned port = 0;
  if (sscanf(addr, "%63[^:]:%u", host, &port) != 2 || port == 0 || port > 65535)
    fail("SRL_BRIDGE_ADDR must be HOST:PORT");
  cfg->peer.sin_family = AF_INET;
  cfg->peer.sin_port = htons((uint16_t)port);
  if (inet_pton(AF_INET, host, &cfg->peer.sin_addr) != 1 ||
      ntohl(cfg->peer.sin_addr.s_addr) >> 24 != 127)
    fail("SRL_BRIDGE_ADDR must be a loopback IPv4 address");
  const char *token = need_env("SRL_BRIDGE_TOKEN");
  if (strlen(token) != 2 * SRL_TOKEN_BYTES) fail("SRL_BRIDGE_TOKEN must be 32 hex digits");
  for (int i = 0; i < SRL_TOKEN_BYTES; ++i) {
    unsigned byte;
    if (sscanf(token + 2 * i, "%2x", &byte) != 1) fail("SRL_BRIDGE_TOKEN must be 32 hex digits");
    cfg->token[i] = (uint8_t)byte;
  }
  cfg->episode = (uint32_t)strtoul(need_env("SRL_BRIDGE_EPISODE"), nullptr, 10);
  cfg->frame_skip = atoi(need_env("SRL_BRIDGE_FRAME_SKIP"));
  if (cfg->frame_skip < 1) fail("SRL_BRIDGE_FRAME_SKIP must be >= 1");
  cfg->watchdog_ms = (int)(1000.0 * atof(need_env("SRL_BRIDGE_WATCHDOG_S")));
  if (cfg->watchdog_ms < 1) fail("SRL_BRIDGE_WATCHDOG_S must be > 0");
  cfg->n_track = parse_list(need_env("SRL_BRIDGE_TRACK_ANGLES"), cfg->track_angle_rad,
                            SRL_MAX_TRACK, (float)(M_PI / 180.0));
  cfg->n_lookahead =
      parse_list(need_env("SRL_BRIDGE_LOOKAHEAD"), cfg->lookahead_m, SRL_MAX_LOOKAHEAD, 1.f);
  cfg->range_m = strtof(need_env("SRL_BRIDGE_RANGE_M"), nullptr);
  if (!(cfg->range_m > 0.f)) fail("SRL_BRIDGE_RANGE_M must be > 0");
  cfg->pixels = atoi(need_env("SRL_BRIDGE_PIXELS"));
  if (cfg->pixels < 0 || cfg->pixels > SRL_MAX_PIXELS) fail("SRL_BRIDGE_PIXELS out of range");
}

void *need_symbol(const char *name) {
  void *p = dlsym(RTLD_DEFAULT, name);
  if (!p) {
    fprintf(stderr, "srl_bridge: symbol %s not found in torcs-bin\n", name);
    fail("pixels need GUI TORCS (torcs-bin without -r) with OpenGL");
  }
  return p;
}

void camera_init(Camera *cam) {
  cam->engine = *(tRmInfo **)need_symbol("ReInfo");
  cam->read_buffer = (void (*)(GLenum))need_symbol("glReadBuffer");
  cam->pixel_store = (void (*)(GLenum, GLint))need_symbol("glPixelStorei");
  cam->read_pixels = (void (*)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void *))need_symbol(
      "glReadPixels");
  cam->screen_size = (void (*)(int *, int *, int *, int *))need_symbol("_Z12GfScrGetSizePiS_S_S_");
  cam->timer_func = (void (*)(unsigned int, void (*)(int), int))need_symbol("glutTimerFunc");
  if (!cam->engine) fail("TORCS's race engine is not running");
  if (!cam->engine->_reGraphicItf.refresh)
    fail("pixels need GUI TORCS: this TORCS has no graphics module loaded (console mode?)");
}

/* Let the engine run simulation steps back to back: its movie-capture mode steps the simulation
 * until one frame interval of simulated time has passed, then renders; with an interval the race
 * never reaches it never renders (nor captures) by itself, and is never tied to the wall clock. */
void camera_take_over(Camera *cam) {
  tRmInfo *e = cam->engine;
  e->movieCapture.deltaSimu = RCM_MAX_DT_SIMU;
  e->movieCapture.deltaFrame = 1e12;
  e->movieCapture.lastFrame = e->_reCurTime;
  static char no_output[] = "/nonexistent";  // only used if a frame is ever captured
  e->movieCapture.outputBase = no_output;
  e->_displayMode = RM_DISP_MODE_CAPTURE;
  cam->taken_over = true;
}

/* A GLUT timer callback: the main loop's next turn after rbNewRace comes once the engine has set
 * the race up (cars loaded, race screen active) and before its first update. Taking over there
 * runs the prestart back to back too: the engine calls drive() only from its second second of
 * prestart on, which normal pacing would spend in real time drawing frames. */
void take_over_on_race_screen(int) {
  if (bridge && bridge->cfg.pixels && !bridge->camera.taken_over) camera_take_over(&bridge->camera);
}

/* Hand pacing back to the engine so that it leaves its stepping loop and ends the race. */
void camera_release(Camera *cam) {
  if (cam->taken_over) {
    cam->engine->movieCapture.deltaFrame = 0.0;
    cam->engine->_displayMode = RM_DISP_MODE_NORMAL;
  }
}

/* Render the current state with TORCS's own graphics module into the back buffer and copy it,
 * top row first, into out (side x side RGB). */
void camera_grab(Camera *cam, int side, uint8_t *out) {
  tRmInfo *e = cam->engine;
  e->_reGraphicItf.refresh(e->s);
  int sw, sh, vw, vh;
  cam->screen_size(&sw, &sh, &vw, &vh);
  if (vw != side || vh != side) {
    fprintf(stderr, "srl_bridge: TORCS view is %dx%d, expected %dx%d\n", vw, vh, side, side);
    fail("the TORCS window size does not match SRL_BRIDGE_PIXELS");
  }
  static uint8_t rows[SRL_MAX_PIXELS * SRL_MAX_PIXELS * 3];
  cam->pixel_store(GL_PACK_ALIGNMENT, 1);
  cam->read_buffer(GL_BACK);
  cam->read_pixels((sw - vw) / 2, (sh - vh) / 2, vw, vh, GL_RGB, GL_UNSIGNED_BYTE, rows);
  const int stride = 3 * side;
  for (int y = 0; y < side; ++y)  // GL's origin is the bottom left corner
    memcpy(out + y * stride, rows + (side - 1 - y) * stride, stride);
}

float wrap_angle(float a) {
  while (a > (float)M_PI) a -= (float)(2 * M_PI);
  while (a < (float)-M_PI) a += (float)(2 * M_PI);
  return a;
}

/* Distance along a ray from (x, y) in direction (dx, dy) to the edge of the road.
 *
 * Sphere tracing in track coordinates: at every point the smaller of toLeft/toRight is the
 * distance to the nearest road edge (exact for straights and arcs), so stepping by it can never
 * jump over an edge. It follows the segment chain through RtTrackGlobal2Local's hint, so curves
 * and width changes need no special cases. A small overshoot (where the edge is not parallel to
 * the axis, e.g. width changes) is refined by bisection. */
float cast_ray(tTrackSeg *seg, float x, float y, float dx, float dy, float range) {
  const float kHit = 0.01f;
  tTrkLocPos p;
  float t = 0.f, inside_t = 0.f;
  for (int i = 0; i < 256; ++i) {
    RtTrackGlobal2Local(seg, x + t * dx, y + t * dy, &p, TR_LPOS_MAIN);
    seg = p.seg;
    float margin = p.toLeft < p.toRight ? p.toLeft : p.toRight;
    if (margin < 0.f) {  // overshot: bisect between the last inside point and here
      float lo = inside_t, hi = t;
      for (int k = 0; k < 12 && hi - lo > kHit; ++k) {
        float mid = 0.5f * (lo + hi);
        RtTrackGlobal2Local(seg, x + mid * dx, y + mid * dy, &p, TR_LPOS_MAIN);
        float m = p.toLeft < p.toRight ? p.toLeft : p.toRight;
        (m < 0.f ? hi : lo) = mid;
      }
      return lo;
    }
    if (margin < kHit) return t;
    inside_t = t;
    t += margin;
    if (t >= range) return range;
  }
  return t;
}

float curvature_at(const tTrkLocPos &pos, float ahead_m) {
  tTrackSeg *seg = pos.seg;
  float into = seg->type == TR_STR ? pos.toStart : pos.toStart * seg->radius;
  float left = seg->length - into;
  while (ahead_m > left) {
    ahead_m -= left;
    seg = seg->next;
    left = seg->length;
  }
  if (seg->type == TR_LFT) return 1.f / seg->radius;
  if (seg->type == TR_RGT) return -1.f / seg->radius;
  return 0.f;
}

void write_header(uint8_t *buf, uint32_t magic, uint16_t kind, uint32_t episode, uint32_t step) {
  uint16_t version = SRL_VERSION;
  memcpy(buf, &magic, 4);
  memcpy(buf + 4, &version, 2);
  memcpy(buf + 6, &kind, 2);
  memcpy(buf + 8, &episode, 4);
  memcpy(buf + 12, &step, 4);
}

void send_obs(Bridge *b, tCarElt *car, tSituation *s, uint32_t flags) {
  const Config &c = b->cfg;
  static uint8_t buf[SRL_HEADER_BYTES + SRL_OBS_META_BYTES +
                     4 * (SRL_OBS_FIXED_FLOATS + SRL_MAX_TRACK + SRL_MAX_LOOKAHEAD) +
                     3 * SRL_MAX_PIXELS * SRL_MAX_PIXELS];
  float f[SRL_OBS_FIXED_FLOATS + SRL_MAX_TRACK + SRL_MAX_LOOKAHEAD];

  tTrkLocPos &pos = car->_trkPos;
  float half_width = 0.5f * RtTrackGetWidth(pos.seg, pos.toStart);
  float track_pos = pos.toMiddle / half_width;
  float angle = wrap_angle(car->_yaw - RtTrackSideTgAngleL(&pos));

  f[SRL_F_SPEED_X] = car->_speed_x;
  for (int i = 0; i < 4; ++i) f[SRL_F_WHEEL_SPIN + i] = car->_wheelSpinVel(i);
  f[SRL_F_TRACK_POS] = track_pos;
  f[SRL_F_ANGLE] = angle;
  f[SRL_F_SPEED_MPS] = car->_speed_x;
  f[SRL_F_DISTANCE_M] = car->_distFromStartLine;
  f[SRL_F_ELAPSED_S] = (float)(s->currentTime - b->start_time);

  float *track = f + SRL_CORE_FLOATS;
  if (fabsf(track_pos) > 1.f) {
    for (int i = 0; i < c.n_track; ++i) track[i] = -1.f;
  } else {
    for (int i = 0; i < c.n_track; ++i) {
      float dir = car->_yaw + c.track_angle_rad[i];
      track[i] = cast_ray(pos.seg, car->_pos_X, car->_pos_Y, cosf(dir), sinf(dir), c.range_m);
    }
  }
  float *curv = track + c.n_track;
  for (int i = 0; i < c.n_lookahead; ++i) curv[i] = curvature_at(pos, c.lookahead_m[i]);

  float *scr = curv + c.n_lookahead;
  scr[SRL_S_ANGLE] = -angle;
  scr[SRL_S_CUR_LAP_TIME] = car->_curLapTime;
  scr[SRL_S_DAMAGE] = (float)car->_dammage;
  scr[SRL_S_DIST_FROM_START] = car->_distFromStartLine;
  scr[SRL_S_DIST_RACED] = (float)b->dist_raced;
  scr[SRL_S_FUEL] = car->_fuel;
  scr[SRL_S_GEAR] = (float)car->_gear;
  scr[SRL_S_LAST_LAP_TIME] = car->_lastLapTime;
  scr[SRL_S_RACE_POS] = (float)car->_pos;
  scr[SRL_S_RPM] = car->_enginerpm * 10.f;
  scr[SRL_S_SPEED_X] = car->_speed_x * 3.6f;
  scr[SRL_S_SPEED_Y] = car->_speed_y * 3.6f;
  scr[SRL_S_SPEED_Z] = car->_speed_z * 3.6f;
  scr[SRL_S_TRACK_POS] = track_pos;
  for (int i = 0; i < 4; ++i) scr[SRL_S_WHEEL_SPIN_VEL + i] = car->_wheelSpinVel(i);
  scr[SRL_S_Z] = car->_pos_Z - RtTrackHeightL(&pos);

  int n_floats = SRL_OBS_FIXED_FLOATS + c.n_track + c.n_lookahead;
  write_header(buf, SRL_MAGIC_OBS, SRL_KIND_OBS, c.episode, b->step);
  uint16_t n_track = (uint16_t)c.n_track, n_lookahead = (uint16_t)c.n_lookahead;
  uint32_t image_bytes = (uint32_t)(3 * c.pixels * c.pixels);
  memcpy(buf + 16, &flags, 4);
  memcpy(buf + 20, &n_track, 2);
  memcpy(buf + 22, &n_lookahead, 2);
  memcpy(buf + 24, &image_bytes, 4);
  memcpy(buf + 28, f, 4 * n_floats);
  if (c.pixels) camera_grab(&b->camera, c.pixels, buf + 28 + 4 * n_floats);
  if (send(b->sock, buf, 28 + 4 * n_floats + image_bytes, 0) < 0)
    fail("send to the client failed");
}

/* The next datagram from the client; exits TORCS when none comes within the watchdog time. */
ssize_t receive_datagram(Bridge *b, uint8_t *buf, size_t size) {
  pollfd pfd = {b->sock, POLLIN, 0};
  for (;;) {
    int ready = poll(&pfd, 1, b->cfg.watchdog_ms);
    if (ready == 0) fail("no reply from the client within SRL_BRIDGE_WATCHDOG_S; exiting");
    if (ready < 0) {
      if (errno == EINTR) continue;
      fail("poll failed");
    }
    ssize_t n = recv(b->sock, buf, size, 0);
    if (n >= 0) return n;
    if (errno != EINTR && errno != ECONNREFUSED) fail("recv failed");
    // ECONNREFUSED: an earlier send found no client socket yet; try again
  }
}

/* Block until the client's reply for (episode, step) arrives; discard anything else. */
void await_reply(Bridge *b, tSituation *s) {
  uint8_t buf[64];
  for (;;) {
    ssize_t n = receive_datagram(b, buf, sizeof(buf));
    if (n < SRL_HEADER_BYTES) continue;
    uint32_t magic, episode, step;
    uint16_t version, kind;
    memcpy(&magic, buf, 4);
    memcpy(&version, buf + 4, 2);
    memcpy(&kind, buf + 6, 2);
    memcpy(&episode, buf + 8, 4);
    memcpy(&step, buf + 12, 4);
    if (magic != SRL_MAGIC_CMD || version != SRL_VERSION) continue;
    if (episode != b->cfg.episode || step != b->step) continue;  // stale or foreign: discard
    if (kind == SRL_KIND_ACT && n == SRL_ACT_BYTES) {
      memcpy(&b->steer, buf + 16, 4);
      memcpy(&b->accel, buf + 20, 4);
      memcpy(&b->brake, buf + 24, 4);
      b->periods_left = b->cfg.frame_skip;
      return;
    }
    if (kind == SRL_KIND_END && n == SRL_END_BYTES) {
      uint32_t next_episode;
      memcpy(&next_episode, buf + 16, 4);
      char text[16];
      snprintf(text, sizeof(text), "%u", next_episode);
      setenv("SRL_BRIDGE_EPISODE", text, 1);  // survives the module reload before the next race
      b->ending = true;
      s->_raceState = RM_RACE_ENDED;
      camera_release(&b->camera);
      return;
    }
  }
}

/* Shift up near the red line, down when the lower gear would still be well below it. */
int auto_gear(tCarElt *car) {
  int gear = car->_gear;
  if (gear < 1) return 1;
  float redline = car->_enginerpmRedLine;
  float ratio = car->_gearRatio[gear + car->_gearOffset];
  int top = car->_gearNb - car->_gearOffset - 1;
  if (car->_enginerpm > 0.9f * redline && gear < top) return gear + 1;
  if (gear > 1) {
    float lower = car->_gearRatio[gear - 1 + car->_gearOffset];
    if (car->_enginerpm * lower / ratio < 0.65f * redline) return gear - 1;
  }
  return gear;
}

void apply_controls(Bridge *b, tCarElt *car) {
  car->_steerCmd = b->steer;
  car->_accelCmd = b->accel;
  car->_brakeCmd = b->brake;
  car->_clutchCmd = 0.f;
  car->_gearCmd = auto_gear(car);
}

void update_distance(Bridge *b, tCarElt *car) {
  float d = car->_distFromStartLine;
  float delta = d - b->last_dist_from_start;
  float length = b->track->length;
  if (delta > 0.5f * length) delta -= length;  // crossed the line backwards
  if (delta < -0.5f * length) delta += length;  // crossed the line forwards
  b->dist_raced += delta;
  b->last_dist_from_start = d;
}

void rb_new_track(int, tTrack *track, void *, void **car_settings, tSituation *) {
  bridge->track = track;
  *car_settings = nullptr;  // the car's default setup
}

void rb_new_race(int, tCarElt *, tSituation *) {
  Bridge *b = bridge;
  read_config(&b->cfg);
  b->sock = socket(AF_INET, SOCK_DGRAM, 0);
  if (b->sock < 0) fail("cannot create a UDP socket");
  sockaddr_in local = {};
  local.sin_family = AF_INET;
  local.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // never reachable from other hosts
  if (bind(b->sock, (sockaddr *)&local, sizeof(local)) < 0) fail("cannot bind 127.0.0.1");
  if (connect(b->sock, (sockaddr *)&b->cfg.peer, sizeof(b->cfg.peer)) < 0)
    fail("cannot connect to SRL_BRIDGE_ADDR");
  // This race's socket has a port of its own: the token tells the client it is the bridge's.
  uint8_t hello[SRL_HELLO_BYTES];
  write_header(hello, SRL_MAGIC_OBS, SRL_KIND_HELLO, b->cfg.episode, 0);
  memcpy(hello + SRL_HEADER_BYTES, b->cfg.token, SRL_TOKEN_BYTES);
  if (send(b->sock, hello, sizeof(hello), 0) < 0 && errno != ECONNREFUSED)
    fail("cannot send HELLO to the client");
  if (b->cfg.pixels) {
    camera_init(&b->camera);
    b->camera.timer_func(0, take_over_on_race_screen, 0);
  }
}

void rb_drive(int, tCarElt *car, tSituation *s) {
  Bridge *b = bridge;
  if (b->cfg.pixels && !b->camera.taken_over) camera_take_over(&b->camera);
  if (s->_raceState & RM_RACE_ENDED) camera_release(&b->camera);
  if (b->ending) {
    // The engine only ends the race at the end of its current batch of simulated time, and
    // overwrites the state during prestart, so keep asking until it happens.
    s->_raceState = RM_RACE_ENDED;
    car->_accelCmd = 0.f;
    car->_brakeCmd = 1.f;
    return;
  }
  if (s->currentTime < 0.0 || !(s->_raceState & RM_RACE_RUNNING)) {
    // Prestart: hidden from the client; the engine forces neutral and freezes the car anyway.
    car->_accelCmd = 0.f;
    car->_brakeCmd = 1.f;
    car->_steerCmd = 0.f;
    return;
  }
  if (!b->started) {
    b->started = true;
    b->start_time = s->currentTime;
    b->last_dist_from_start = car->_distFromStartLine;
    send_obs(b, car, s, SRL_FLAG_FIRST);
    await_reply(b, s);
  } else {
    update_distance(b, car);
    if (--b->periods_left <= 0) {
      uint32_t flags = 0;
      if (!b->lap_reported && b->dist_raced >= b->track->length) {
        flags |= SRL_FLAG_LAP_COMPLETE;
        b->lap_reported = true;
      }
      if (car->_state & (RM_CAR_STATE_OUT | RM_CAR_STATE_ELIMINATED | RM_CAR_STATE_BROKEN))
        flags |= SRL_FLAG_CAR_OUT;
      ++b->step;
      send_obs(b, car, s, flags);
      await_reply(b, s);
    }
  }
  if (!b->ending) apply_controls(b, car);
}

void rb_shutdown(int) {
  Bridge *b = bridge;
  if (b->sock >= 0) {
    if (b->started && !b->ending) {  // TORCS ended the race on its own: tell the client
      uint8_t buf[SRL_HEADER_BYTES];
      write_header(buf, SRL_MAGIC_OBS, SRL_KIND_BYE, b->cfg.episode, b->step);
      send(b->sock, buf, sizeof(buf), 0);
    }
    close(b->sock);
  }
  delete b;
  bridge = nullptr;
}

int init_robot(int index, void *pt) {
  tRobotItf *itf = (tRobotItf *)pt;
  bridge = new Bridge();
  itf->rbNewTrack = rb_new_track;
  itf->rbNewRace = rb_new_race;
  itf->rbEndRace = nullptr;
  itf->rbDrive = rb_drive;
  itf->rbPitCmd = nullptr;
  itf->rbShutdown = rb_shutdown;
  itf->index = index;
  return 0;
}

}  // namespace

/* Module entry point, named after the module file. TORCS free()s name and desc at unload, so they
 * must be heap strings. One instance (index 0): one car per TORCS process. */
extern "C" int srl_bridge(tModInfo *info) {
  memset(info, 0, MAX_MOD_ITF * sizeof(tModInfo));
  info[0].name = strdup(kModuleName);
  info[0].desc = strdup("torchrl-srl lockstep bridge to a Python client");
  info[0].fctInit = init_robot;
  info[0].gfId = ROB_IDENT;
  info[0].index = 0;
  return 0;
}

extern "C" int srl_bridgeShut() { return 0; }
