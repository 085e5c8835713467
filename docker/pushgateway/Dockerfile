# Prometheus Pushgateway from Debian's own package, on the same base as the other images (so it
# builds where no registry is reachable). Batch jobs push their final metrics here (lander-train
# --pushgateway) and Prometheus scrapes them from it after the job has exited. Build context:
# docker/pushgateway (nothing is copied in).
ARG BASE_IMAGE=debian:bookworm-slim
FROM ${BASE_IMAGE}
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends prometheus-pushgateway \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log
LABEL org.lander.image=pushgateway
USER prometheus
EXPOSE 9091
HEALTHCHECK --interval=5s --timeout=3s --retries=5 \
  CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/9091"]
ENTRYPOINT ["/usr/bin/prometheus-pushgateway"]
CMD ["--web.listen-address=:9091"]
