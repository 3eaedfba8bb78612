# Redis from Debian 12 for deploy/podman-test.sh, where no registry (and so no official redis
# image) is reachable. compose.yaml and k8s/ use the official redis:7.0-bookworm image.
ARG BASE_IMAGE=debian:bookworm-slim
FROM ${BASE_IMAGE}
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends redis-server >/dev/null \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* /var/log/apt/* /var/log/dpkg.log \
 && mkdir -p /data && chown redis:redis /data
USER redis
WORKDIR /data
ENTRYPOINT ["redis-server"]
CMD ["--appendonly", "yes", "--dir", "/data"]
