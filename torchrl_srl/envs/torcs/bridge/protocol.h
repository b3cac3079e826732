/*
 * srl_bridge wire format: one UDP datagram per message over 127.0.0.1, little-endian, packed.
 *
 * Copyright (C) 2026 the torchrl-srl authors.
 * SPDX-License-Identifier: GPL-2.0-or-later
 *
 * The Python side (torchrl_srl/envs/torcs/protocol.py) states the same layout; a test parses this
 * header and checks that both agree.
 *
 * Every message starts with a 16-byte header: magic (u32), version (u16), kind (u16),
 * episode (u32), step (u32). The bridge sends OBS(episode, step) and then blocks until it receives
 * a reply carrying exactly (episode, step); anything else is discarded, so a late or stale reply is
 * never applied to the wrong step.
 *
 * HELLO (bridge -> Python): header (step 0), then the SRL_TOKEN_BYTES token TORCS was launched
 *      with (SRL_BRIDGE_TOKEN); sent first in every race, from that race's socket. The client
 *      accepts datagrams only from the address that sent it, so no other local process can pose
 *      as the bridge.
 * OBS  (bridge -> Python): header, flags (u32), n_track (u16), n_lookahead (u16), image_bytes (u32),
 *      n_track + n_lookahead + SRL_OBS_FIXED_FLOATS float32 values, then image_bytes bytes of an
 *      optional camera image: side x side RGB bytes, top row first (0 bytes without a camera).
 * BYE  (bridge -> Python): header only; the race ended without being asked to (TORCS ended it).
 * ACT  (Python -> bridge): header, steer, accel, brake (float32): applied for frame_skip robot
 *      periods, then the bridge sends OBS(episode, step + 1).
 * END  (Python -> bridge): header, next_episode (u32): end this race; the next race of the event,
 *      if any, starts episode next_episode.
 */
#ifndef SRL_BRIDGE_PROTOCOL_H
#define SRL_BRIDGE_PROTOCOL_H

#define SRL_MAGIC_OBS 0x4f4c5253u /* "SRLO" */
#define SRL_MAGIC_CMD 0x434c5253u /* "SRLC" */
#define SRL_VERSION 2

#define SRL_KIND_OBS 1
#define SRL_KIND_BYE 2
#define SRL_KIND_ACT 3
#define SRL_KIND_END 4
#define SRL_KIND_HELLO 5

#define SRL_HEADER_BYTES 16
#define SRL_OBS_META_BYTES 12
#define SRL_ACT_BYTES 28
#define SRL_END_BYTES 20
#define SRL_TOKEN_BYTES 16
#define SRL_HELLO_BYTES (SRL_HEADER_BYTES + SRL_TOKEN_BYTES)

/* OBS flags */
#define SRL_FLAG_FIRST 1u        /* first observation of the episode (after the hidden prestart) */
#define SRL_FLAG_LAP_COMPLETE 2u /* distRaced reached one track length during this step */
#define SRL_FLAG_CAR_OUT 4u      /* TORCS took the car out of the race (eliminated, DNF, broken) */

/*
 * OBS float layout. Core block (SI units, the shared env keys' conventions), then the track
 * range finders (n_track), then the curvature lookahead (n_lookahead), then the SCR block (SCR
 * names, SCR units and signs).
 */
#define SRL_F_SPEED_X 0      /* m/s, car frame, longitudinal          } "car": speed + */
#define SRL_F_WHEEL_SPIN 1   /* 4 x rad/s, FR FL RR RL                 } 4 wheel spins  */
#define SRL_F_TRACK_POS 5    /* toMiddle / (width / 2), + left */
#define SRL_F_ANGLE 6        /* rad, car heading minus track axis heading, + = car points left */
#define SRL_F_SPEED_MPS 7    /* = speed_x again, so that the state block is one slice */
#define SRL_F_DISTANCE_M 8   /* distance from the start line along the track, m */
#define SRL_F_ELAPSED_S 9    /* simulated seconds since the episode started */
#define SRL_CORE_FLOATS 10
/* SCR block, relative to its start */
#define SRL_S_ANGLE 0        /* rad, track axis minus car heading (SCR sign) */
#define SRL_S_CUR_LAP_TIME 1 /* s */
#define SRL_S_DAMAGE 2       /* damage points */
#define SRL_S_DIST_FROM_START 3 /* m */
#define SRL_S_DIST_RACED 4   /* m since the episode started, backwards driving subtracts */
#define SRL_S_FUEL 5         /* l */
#define SRL_S_GEAR 6         /* -1 .. 6 */
#define SRL_S_LAST_LAP_TIME 7 /* s */
#define SRL_S_RACE_POS 8     /* position in the race */
#define SRL_S_RPM 9          /* engine rad/s x 10, as SCR reports it */
#define SRL_S_SPEED_X 10     /* km/h */
#define SRL_S_SPEED_Y 11     /* km/h */
#define SRL_S_SPEED_Z 12     /* km/h */
#define SRL_S_TRACK_POS 13   /* as SRL_F_TRACK_POS */
#define SRL_S_WHEEL_SPIN_VEL 14  /* 4 x rad/s */
#define SRL_S_Z 18           /* m, centre of gravity above the track surface */
#define SRL_SCR_FLOATS 19
#define SRL_OBS_FIXED_FLOATS (SRL_CORE_FLOATS + SRL_SCR_FLOATS)

#define SRL_MAX_TRACK 64
#define SRL_MAX_LOOKAHEAD 16
#define SRL_MAX_PIXELS 128 /* largest camera image side; the image is side x side x RGB */

#endif
