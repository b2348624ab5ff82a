#!/usr/bin/env python3
"""Writes a synthetic Live Link Face session as a Live Link recording (docs/ingest.md): 60 fps
datagrams in the app's version-6 layout, every field big-endian, with blinks, speech, a smile,
brow raises and a frown, head sway, gaze saccades, tracker jitter and a second without a face.
Deterministic: the same arguments give the same bytes.

    python3 tools/livelink/make_session.py session.llrec [--seconds 30] [--seed 13]

The layout and the recording format are the project's own reading of the sources cited in
docs/ingest.md; no code from elsewhere.
"""
import argparse
import math
import random
import struct

MAGIC = b"facsimile live link recording 1\n"
CURVES = [
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft",
    "eyeSquintLeft", "eyeWideLeft", "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight",
    "eyeLookOutRight", "eyeLookUpRight", "eyeSquintRight", "eyeWideRight", "jawForward",
    "jawLeft", "jawRight", "jawOpen", "mouthClose", "mouthFunnel", "mouthPucker", "mouthLeft",
    "mouthRight", "mouthSmileLeft", "mouthSmileRight", "mouthFrownLeft", "mouthFrownRight",
    "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight",
    "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper", "mouthPressLeft",
    "mouthPressRight", "mouthLowerDownLeft", "mouthLowerDownRight", "mouthUpperUpLeft",
    "mouthUpperUpRight", "browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft",
    "browOuterUpRight", "cheekPuff", "cheekSquintLeft", "cheekSquintRight", "noseSneerLeft",
    "noseSneerRight", "tongueOut", "headYaw", "headPitch", "headRoll", "leftEyeYaw",
    "leftEyePitch", "leftEyeRoll", "rightEyeYaw", "rightEyePitch", "rightEyeRoll",
]
INDEX = {name: i for i, name in enumerate(CURVES)}
FPS = 60
DEVICE = b"7E2A61C4-3B9D-4F08-A5E6-1C2D3E4F5A6B"
SUBJECT = b"facsimile-session"


def string_field(data):
    return struct.pack(">i", len(data)) + data


def datagram(frame, curves):
    head = bytes([6]) + string_field(DEVICE) + string_field(SUBJECT)
    if curves is None:  # no face in view: the header alone
        return head
    return (head + struct.pack(">ifii", frame, 0.0, FPS, 1) + bytes([len(CURVES)]) +
            struct.pack(">%df" % len(CURVES), *curves))


def envelope(t, start, end, ramp):
    """0 outside [start, end], 1 inside, with linear ramps of `ramp` seconds."""
    if t <= start or t >= end:
        return 0.0
    return min(1.0, (t - start) / ramp, (end - t) / ramp)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output")
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--seed", type=int, default=13)
    args = parser.parse_args()
    rng = random.Random(args.seed)

    blinks, t = [], 0.8
    while t < args.seconds:
        blinks.append(t)
        t += rng.uniform(2.5, 5.0)
    saccades, t, gaze = [], 0.0, (0.0, 0.0)
    while t < args.seconds:
        saccades.append((t, gaze))
        gaze = (rng.uniform(-15, 15), rng.uniform(-8, 8))
        t += rng.uniform(0.8, 2.0)

    with open(args.output, "wb") as out:
        out.write(MAGIC)
        for n in range(int(args.seconds * FPS)):
            t = n / FPS
            if 26.0 <= t < 27.0:  # the face leaves the camera for a second
                packet = datagram(n, None)
                out.write(struct.pack(">dI", t, len(packet)) + packet)
                continue
            c = [0.0] * len(CURVES)
            # Blinks: 0.25 s closures, the right eye a frame behind.
            for start in blinks:
                for name, lag in (("eyeBlinkLeft", 0.0), ("eyeBlinkRight", 1.0 / FPS)):
                    phase = (t - start - lag) / 0.25
                    if 0.0 <= phase <= 1.0:
                        c[INDEX[name]] = max(c[INDEX[name]], math.sin(math.pi * phase))
            # Speech from 2 to 8 s and 15 to 24 s: the jaw at syllable rate, lips with it.
            talk = max(envelope(t, 2.0, 8.0, 0.3), envelope(t, 15.0, 24.0, 0.3))
            syllable = abs(math.sin(2 * math.pi * 2.2 * t)) * (0.6 + 0.4 * math.sin(0.9 * t))
            c[INDEX["jawOpen"]] = talk * (0.1 + 0.35 * syllable)
            c[INDEX["mouthFunnel"]] = talk * 0.3 * max(0.0, math.sin(2 * math.pi * 0.7 * t))
            c[INDEX["mouthLowerDownLeft"]] = c[INDEX["mouthLowerDownRight"]] = talk * 0.2 * syllable
            # A smile from 9 to 14 s, a little stronger on the left.
            smile = envelope(t, 9.0, 14.0, 0.8)
            c[INDEX["mouthSmileLeft"]] = 0.75 * smile
            c[INDEX["mouthSmileRight"]] = 0.68 * smile
            c[INDEX["cheekSquintLeft"]] = c[INDEX["cheekSquintRight"]] = 0.4 * smile
            # Brows up at 18-20 s, a frown at 21-24 s.
            raise_ = envelope(t, 18.0, 20.0, 0.4)
            c[INDEX["browInnerUp"]] = 0.8 * raise_
            c[INDEX["browOuterUpLeft"]] = c[INDEX["browOuterUpRight"]] = 0.6 * raise_
            frown = envelope(t, 21.0, 24.0, 0.5)
            c[INDEX["browDownLeft"]] = 0.55 * frown
            c[INDEX["browDownRight"]] = 0.5 * frown
            c[INDEX["mouthPressLeft"]] = c[INDEX["mouthPressRight"]] = 0.3 * frown
            # Head sway and gaze saccades (degrees/180, as the app sends rotations).
            c[INDEX["headYaw"]] = 12.0 * math.sin(2 * math.pi * 0.1 * t) / 180.0
            c[INDEX["headPitch"]] = 5.0 * math.sin(2 * math.pi * 0.23 * t) / 180.0
            c[INDEX["headRoll"]] = 3.0 * math.sin(2 * math.pi * 0.07 * t) / 180.0
            yaw, pitch = next(g for s, g in reversed(saccades) if s <= t)
            for eye in ("leftEye", "rightEye"):
                c[INDEX[eye + "Yaw"]] = yaw / 180.0
                c[INDEX[eye + "Pitch"]] = pitch / 180.0
            # Tracker jitter on every blendshape.
            for i in range(52):
                c[i] = min(1.0, max(0.0, c[i] + rng.gauss(0.0, 0.01)))
            packet = datagram(n, c)
            out.write(struct.pack(">dI", t, len(packet)) + packet)


if __name__ == "__main__":
    main()
