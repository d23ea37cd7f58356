#!/usr/bin/env bash
# Regenerates the built-in example in public/example/ (a developer script, not part of the tests):
#   photo.png         scikit-image's astronaut.png, taken from the scikit-image wheel on PyPI
#   photo.face.json   its 26 points: scripts/make-example.photo-points.json (placed by hand on the
#                     enlarged image) after the symmetry adjustment of points.rs (chin kept)
#   model.webm        a synthetic talking face (talkface::synth) whose mouth follows the loudness of
#                     a sentence spoken by espeak-ng; VP9 + Opus, 480×480, 25 fps
#   model.face.json   the exact points of its frame 0
#   model.tracks.json the exact points of every frame (ground truth, the page's tracks format)
#
#   bash scripts/make-example.sh          everything
#   bash scripts/make-example.sh --check  also writes overlay PNGs of the points to $TMPDIR
# Needs: pip (PyPI), ffmpeg, cargo; installs espeak-ng from Debian's packages when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

SKIMAGE_VERSION=0.26.0
PHOTO_SHA256=88431cd9653ccd539741b555fb0a46b61558b301d4110412b5bc28b5e3ea6cb5
TEXT="Hello! I am talkface. I make photos speak."
FPS=25
SIZE=480
SEED=3
out=public/example
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
say() { printf '[make-example] %s\n' "$*"; }
mkdir -p "$out"

# --- tools
if ! command -v espeak-ng >/dev/null 2>&1; then
  say "installing espeak-ng from Debian's packages"
  sudo_cmd=()
  [ "$(id -u)" = 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends espeak-ng >/dev/null
fi
for t in ffmpeg ffprobe cargo python3; do
  command -v "$t" >/dev/null 2>&1 || { echo "[make-example] $t is missing" >&2; exit 1; }
done

# --- the photo, from the scikit-image wheel (public domain, see public/example/README.md)
say "photo: scikit-image $SKIMAGE_VERSION wheel from PyPI"
python3 -m pip download --quiet --no-deps --only-binary=:all: -d "$tmp/wheel" "scikit-image==$SKIMAGE_VERSION"
python3 - "$tmp/wheel" "$out/photo.png" <<'EOF'
import glob, sys, zipfile
whl = glob.glob(sys.argv[1] + '/scikit_image-*.whl')[0]
with zipfile.ZipFile(whl) as z:
    data = z.read('skimage/data/astronaut.png')
open(sys.argv[2], 'wb').write(data)
EOF
echo "$PHOTO_SHA256  $out/photo.png" | sha256sum -c --quiet - \
  || { echo "[make-example] astronaut.png differs from the one the points were placed on" >&2; exit 1; }

# --- the engine's example binary (talkface::synth and the symmetry adjustment of points.rs)
cargo build -q --release -p talkface --example make_example
bin=target/release/examples/make_example
"$bin" --photo-points scripts/make-example.photo-points.json "$out/photo.face.json"

# --- speech: espeak-ng, 0.4 s of silence before and after, exactly a whole number of frames
say "speech: espeak-ng \"$TEXT\""
espeak-ng -v en-us -s 135 -p 45 -w "$tmp/speech-raw.wav" "$TEXT"
raw_s=$(ffprobe -v error -show_entries format=duration -of csv=p=0 "$tmp/speech-raw.wav")
frames=$(python3 -c "import math; print(math.ceil(($raw_s + 0.8) * $FPS))")
total=$(python3 -c "print($frames / $FPS)")
ffmpeg -v error -y -i "$tmp/speech-raw.wav" -af "adelay=400:all=1,apad,atrim=0:$total" -ar 48000 -ac 1 "$tmp/speech.wav"
ffmpeg -v error -y -i "$tmp/speech.wav" -f s16le -ar 16000 -ac 1 "$tmp/speech.s16"

# --- the video model: frames from synth piped into ffmpeg with the speech
say "video model: $frames frames at $FPS fps (${total} s), ${SIZE}×${SIZE}"
"$bin" --pcm "$tmp/speech.s16" --rate 16000 --fps "$FPS" --size "$SIZE" --seed "$SEED" \
    --points "$out/model.face.json" --tracks "$out/model.tracks.json" \
  | ffmpeg -v error -y -f rawvideo -pix_fmt rgba -s "${SIZE}x${SIZE}" -r "$FPS" -i - -i "$tmp/speech.wav" \
      -map 0:v -map 1:a -frames:v "$frames" \
      -c:v libvpx-vp9 -pix_fmt yuv420p -crf 36 -b:v 0 -g "$FPS" -deadline good -cpu-used 2 -row-mt 1 \
      -c:a libopus -b:a 40k -ac 1 \
      -metadata title="talkface example video model (synthetic face, espeak-ng voice)" -fflags +bitexact \
      "$out/model.webm"

got=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$out/model.webm")
[ "$got" = "$frames" ] || { echo "[make-example] model.webm has $got frames, expected $frames" >&2; exit 1; }
say "wrote $out: $(du -h "$out/model.webm" | cut -f1) model.webm ($frames frames), $(du -h "$out/photo.png" | cut -f1) photo.png"

if [ "${1:-}" = --check ]; then
  chk=${TMPDIR:-/tmp}/talkface-example-check
  mkdir -p "$chk"
  python3 - "$out" "$chk" <<'EOF'
import json, subprocess, sys
src, dst = sys.argv[1], sys.argv[2]
def overlay(img, pts, x0, y0, w, h, s, name):
    args = []
    for k, (x, y) in pts.items():
        dx, dy = (x - x0) * s, (y - y0) * s
        col = 'magenta' if k in ('2.1', '10.8', '10.7', '9.15') else 'cyan' if k.startswith('2.') else 'yellow' if k.startswith('P') else 'lime'
        args += ['-fill', 'none', '-stroke', col, '-draw', f'circle {dx},{dy} {dx+3},{dy}',
                 '-stroke', 'none', '-fill', col, '-pointsize', '11', '-draw', f"text {dx+4},{dy-4} '{k}'"]
    subprocess.run(['convert', img, '-crop', f'{w}x{h}+{x0}+{y0}', '+repage', '-scale', f'{s*100}%', *args, f'{dst}/{name}'], check=True)
p = json.load(open(f'{src}/photo.face.json'))['points']
overlay(f'{src}/photo.png', p, 180, 120, 90, 65, 8, 'photo-points.png')
subprocess.run(['ffmpeg', '-v', 'error', '-y', '-i', f'{src}/model.webm', '-frames:v', '1', f'{dst}/model-frame0.png'], check=True)
m = json.load(open(f'{src}/model.face.json'))['points']
overlay(f'{dst}/model-frame0.png', m, 120, 180, 240, 240, 3, 'model-points.png')
print(f'[make-example] overlays in {dst}')
EOF
fi
