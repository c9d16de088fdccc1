#!/bin/sh
# Download the CLIP ViT-B/32 weights and tokenizer text2scene uses (openai/clip-vit-base-patch32
# from huggingface.co): config.json, model.safetensors, vocab.json, merges.txt.
# The weights are not redistributable, so text2scene does not ship them; this script fetches them
# for users who have internet access. Without them text2scene runs colour-guided only.
#
# usage: tools/get-clip.sh [--force] [DIR]
#   DIR      where to put the files (default: ${XDG_DATA_HOME:-~/.local/share}/text2scene/clip-vit-base-patch32,
#            where text2scene looks when neither --clip nor T2S_CLIP is given)
#   --force  download again even when a complete copy is there
# environment: HF_ENDPOINT (default https://huggingface.co, e.g. a mirror), CLIP_REVISION (default main)
set -eu

REPO="openai/clip-vit-base-patch32"
ENDPOINT="${HF_ENDPOINT:-https://huggingface.co}"
REVISION="${CLIP_REVISION:-main}"
# name and smallest plausible size in bytes (a truncated or error-page download is smaller)
FILES="config.json:300 vocab.json:500000 merges.txt:400000 model.safetensors:500000000"

die() { echo "get-clip.sh: $*" >&2; exit 1; }

force=0
dir=""
for a in "$@"; do
    case "$a" in
        -h|--help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        --force) force=1 ;;
        -*) echo "get-clip.sh: unknown option '$a' (see --help)" >&2; exit 2 ;;
        *) [ -z "$dir" ] || { echo "get-clip.sh: only one DIR (see --help)" >&2; exit 2; }; dir="$a" ;;
    esac
done
[ -n "$dir" ] || dir="${XDG_DATA_HOME:-$HOME/.local/share}/text2scene/clip-vit-base-patch32"

if command -v curl >/dev/null 2>&1; then tool=curl
elif command -v wget >/dev/null 2>&1; then tool=wget
else die "needs curl or wget"
fi

file_size() { wc -c < "$1" | tr -d ' '; }

# Expected size (and sha256 for LFS files) from the server's headers: huggingface.co answers a
# HEAD request for a /resolve/ URL with X-Linked-Size / X-Linked-Etag (LFS) or Content-Length.
remote_headers() {
    if [ "$tool" = curl ]; then
        curl -sSIL --max-time 60 --retry 2 "$1" 2>&1
    else
        wget -q -S --spider --timeout=60 --tries=2 "$1" 2>&1
    fi
}
header_value() { # name, headers text: last value of that header (case-insensitive)
    printf '%s\n' "$2" | tr -d '\r' | sed -n "s/^ *$1: *//Ip" | tail -n 1
}

download() { # url, output
    if [ "$tool" = curl ]; then
        curl -fL --retry 3 --connect-timeout 30 -C - -o "$2" "$1"
    else
        wget -c --tries=3 --timeout=30 -O "$2" "$1"
    fi
}

created=0
[ -d "$dir" ] || created=1
mkdir -p "$dir" || die "cannot create $dir"
partial="$dir/.partial"
mkdir -p "$partial" || die "cannot create $partial"
# on failure leave nothing that looks finished: only resumable files under .partial, and no
# empty folders
cleanup() {
    rmdir "$partial" 2>/dev/null || true
    [ "$created" = 0 ] || rmdir "$dir" 2>/dev/null || true
}
trap cleanup EXIT

for entry in $FILES; do
    name="${entry%%:*}"
    min="${entry##*:}"
    url="$ENDPOINT/$REPO/resolve/$REVISION/$name"
    headers="$(remote_headers "$url")" || die "cannot reach $ENDPOINT for $name (offline? proxy?): $(printf '%s' "$headers" | tail -n 1)"
    status="$(printf '%s\n' "$headers" | tr -d '\r' | sed -n 's/^ *HTTP\/[0-9.]* \([0-9]*\).*/\1/p' | tail -n 1)"
    case "$status" in
        2??) ;;
        "") die "no answer from $ENDPOINT for $name (offline? proxy?)" ;;
        401|403) die "$url: HTTP $status (access refused; gated model or a proxy?)" ;;
        *) die "$url: HTTP $status" ;;
    esac
    want="$(header_value x-linked-size "$headers")"
    [ -n "$want" ] || want="$(header_value content-length "$headers")"
    sha="$(header_value x-linked-etag "$headers" | tr -d '"' | sed 's/^W\///')"
    case "$want" in ''|*[!0-9]*) want="" ;; esac
    case "$sha" in *[!0-9a-f]*) sha="" ;; esac
    [ ${#sha} -eq 64 ] || sha=""

    if [ "$force" = 0 ] && [ -f "$dir/$name" ] && [ -n "$want" ] && [ "$(file_size "$dir/$name")" = "$want" ]; then
        echo "$name: already complete ($want bytes)"
        continue
    fi
    echo "$name: downloading${want:+ ($want bytes)} from $url"
    [ "$force" = 0 ] || rm -f "$partial/$name"
    have=0
    [ ! -f "$partial/$name" ] || have="$(file_size "$partial/$name")"
    if [ -n "$want" ] && [ "$have" -gt "$want" ]; then rm -f "$partial/$name"; have=0; fi
    if [ -z "$want" ] || [ "$have" != "$want" ]; then
        download "$url" "$partial/$name" || die "$name: download failed (offline? the partial file stays in $partial; run again to resume)"
    fi
    got="$(file_size "$partial/$name")"
    if [ -n "$want" ] && [ "$got" != "$want" ]; then
        die "$name: got $got bytes, the server announced $want (run again to resume)"
    fi
    [ "$got" -ge "$min" ] || die "$name: only $got bytes, expected at least $min (an error page?); see $partial/$name"
    if [ -n "$sha" ] && command -v sha256sum >/dev/null 2>&1; then
        actual="$(sha256sum "$partial/$name" | cut -d' ' -f1)"
        [ "$actual" = "$sha" ] || { rm -f "$partial/$name"; die "$name: sha256 $actual does not match the server's $sha (file removed; run again)"; }
        echo "$name: sha256 ok"
    fi
    mv -f "$partial/$name" "$dir/$name" || die "cannot move $name into $dir"
done
rmdir "$partial" 2>/dev/null || true

# light sanity checks of the contents
grep -q '"vision_config"' "$dir/config.json" || die "$dir/config.json: not a CLIP config"
grep -q '"<|endoftext|>"' "$dir/vocab.json" || die "$dir/vocab.json: not the CLIP vocabulary"
head -c 1 "$dir/merges.txt" | grep -q '#' || die "$dir/merges.txt: not a BPE merges file"

echo
echo "CLIP ViT-B/32 is in $dir"
default_dir="${XDG_DATA_HOME:-$HOME/.local/share}/text2scene/clip-vit-base-patch32"
if [ "$dir" = "$default_dir" ]; then
    echo "text2scene finds it there by itself (text2scene info shows it)"
else
    echo "use it with:   text2scene <command> --clip $dir ..."
    echo "or for all:    export T2S_CLIP=$dir"
fi
echo "check:         text2scene tokenize --vocab $dir \"a photo of a cat\"   (49406 320 1125 539 320 2368 49407)"
