# Prometheus from Debian's own package, on the same base as the service images (so it builds
# where no registry is reachable). Build context: docker/ (for prometheus.yml and the training
# page, prometheus/consoles/lander.html: http://127.0.0.1:9090/consoles/lander.html).
ARG BASE_IMAGE=debian:bookworm-slim
FROM ${BASE_IMAGE}
ENV DEBIAN_FRONTEND=noninteractive
# libjs-moment-timezone ships 210 MB of raw historical tz tables the web UI never loads (it uses
# the bundled builds/); dpkg leaves them out.
RUN echo 'path-exclude /usr/share/javascript/moment-timezone/data/*' \
      >/etc/dpkg/dpkg.cfg.d/lander-no-tz-tables \
 && apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends prometheus \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log \
 && mkdir -p /prometheus && chown prometheus:prometheus /prometheus
COPY prometheus.yml /etc/prometheus/prometheus.yml
COPY prometheus/consoles/ /usr/share/lander/consoles/
LABEL org.lander.image=prometheus
RUN promtool check config /etc/prometheus/prometheus.yml
USER prometheus
EXPOSE 9090
VOLUME /prometheus
HEALTHCHECK --interval=5s --timeout=3s --retries=5 \
  CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/9090"]
ENTRYPOINT ["/usr/bin/prometheus"]
CMD ["--config.file=/etc/prometheus/prometheus.yml", "--storage.tsdb.path=/prometheus", \
     "--web.listen-address=:9090", "--web.enable-lifecycle", \
     "--web.console.libraries=/usr/share/lander/consoles", \
     "--web.console.templates=/usr/share/lander/consoles"]
