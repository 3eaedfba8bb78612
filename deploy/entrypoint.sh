#!/bin/sh
# Entry point of the sgalign image. The first argument picks the program, the rest are its
# flags (every flag --name is also the environment variable SGALIGN_<NAME>):
#   server  sgalign-server   (default)   front end; with SGALIGN_REDIS and SGALIGN_WORKERS=0 a
#                                         front end of a Redis backend, else a whole service
#   worker  sgalign-worker                Redis worker (needs SGALIGN_REDIS)
#   sgalign sgalign                       the command-line client
# Anything else runs as given (e.g. `sh`).
# The shipped model lives in /usr/local/share/sgalign/models; where SGALIGN_MODEL and
# SGALIGN_VOCAB are unset and no --model/--vocab is given, the worker gets the shipped files:
# sgaligner.safetensors and the vocabulary its metadata names (else attributes.txt), as the
# server finds them by itself (service/server/served_model.h).
set -eu
models=/usr/local/share/sgalign/models

shipped_model_env() {
  for arg in "$@"; do
    case $arg in --model|--model=*|--vocab|--vocab=*) return 0 ;; esac
  done
  if [ -z "${SGALIGN_MODEL:-}" ] && [ -f "$models/sgaligner.safetensors" ]; then
    export SGALIGN_MODEL="$models/sgaligner.safetensors"
  fi
  if [ -z "${SGALIGN_VOCAB:-}" ] && [ -n "${SGALIGN_MODEL:-}" ]; then
    # "vocabulary" in the safetensors header's metadata (JSON after an 8-byte length).
    named=$(head -c 1048576 "$SGALIGN_MODEL" |
            grep -ao '"vocabulary" *: *"[^"/]*"' | head -n 1 | sed 's/.*: *"\(.*\)"/\1/') || true
    dir=$(dirname "$SGALIGN_MODEL")
    for vocab in "$named" attributes.txt; do
      if [ -n "$vocab" ] && [ -f "$dir/$vocab" ]; then
        export SGALIGN_VOCAB="$dir/$vocab"
        break
      fi
    done
  fi
}

command=${1:-server}
[ "$#" -gt 0 ] && shift
case $command in
  server) exec sgalign-server "$@" ;;
  worker) shipped_model_env "$@"; exec sgalign-worker "$@" ;;
  sgalign|client) exec sgalign "$@" ;;
  *) exec "$command" "$@" ;;
esac
