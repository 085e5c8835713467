# The stack's credentials maker (service `pki` in compose.yaml): the openssl CLI and the scripts
# that make a throwaway CA, the server and client certificates and the bearer tokens. It runs
# once at stack start, as root so that it can hand the files in the `pki` volume to uid 10001
# (the server and trainer images' user), and exits. Build context: the repository root.
ARG BASE_IMAGE=debian:bookworm-slim
FROM ${BASE_IMAGE}
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends openssl \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log
COPY scripts/make-test-pki.sh scripts/make-token.sh docker/pki/stack-pki.sh /usr/local/bin/
LABEL org.lander.image=pki
ENTRYPOINT ["stack-pki.sh"]
# Keeps a set that is still valid for the same names, so a second `up` leaves running servers'
# files alone; `docker-compose down -v` discards it.
CMD ["--if-missing", "--owner", "10001:10001", "/pki", "server"]
