#!/bin/sh
# Entry point of the sgalign image. The first argument picks the program, the rest are its
# flags (every flag --name is also the environment variable SGALIGN_<NAME>):
#   server  sgalign-server   (default)   front end; with SGALIGN_REDIS and SGALIGN_WORKERS=0 a
#                                         front end of a Redis backend, else a whole service
#   worker  sgalign-worker                Redis worker (needs SGALIGN_REDIS)
#   sgalign sgalign                       the command-line client
# Anything else runs as given (e.g. `sh`).
# The shipped model lives in /usr/local/share/sgalign/models; where SGALIGN_MODEL and
# SGALIGN_VOCAB are unset and no --model/--vocab is given, the worker gets the shipped files
# (the server finds them there by itself).
set -eu
models=/usr/local/share/sgalign/models

shipped_model_env() {
  for arg in "$@"; do
    case $arg in --model|--model=*|--vocab|--vocab=*) return 0 ;; esac
  done
  if [ -z "${SGALIGN_MODEL:-}" ] && [ -f "$models/sgaligner.safetensors" ]; then
    export SGALIGN_MODEL="$models/sgaligner.safetensors"
  fi
  if [ -z "${SGALIGN_VOCAB:-}" ] && [ -f "$models/attributes.txt" ]; then
    export SGALIGN_VOCAB="$models/attributes.txt"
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
