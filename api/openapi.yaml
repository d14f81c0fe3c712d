openapi: 3.1.0
info:
  title: Sandpile job service
  version: 0.1.0
  summary: DEM sandpile simulations run as jobs.
  description: |
    Submit a job spec (`api/job-spec.schema.json`), poll its status document (OGC API -
    Processes vocabulary: `jobID`, `status`, `progress`, ...), then download its results,
    time series and spectrum. Jobs run in a worker pool of the server, never in the HTTP
    threads; job state lives only in the server's SQLite store, and a server killed mid-run
    resumes its running jobs from their last checkpoints, with bit-identical results.

    Units: m = g = d = 1 with d the largest particle diameter; lengths in d, times in
    sqrt(d/g), energies in m g d.

    Sweeps (`/sweeps`, `api/sweep.schema.json`) run one job spec over a grid of parameter
    values with several replicas per point: validated and costed as a whole, their children
    are ordinary jobs (`GET /jobs?sweep=`), and their results are pooled into one row per
    grid point.

    Every error is an RFC 9457 problem document (`application/problem+json`); see the
    `Problem` schema for the problem types.

    Authentication: when the server has a token (`--token-file FILE`, `$SANDPILE_TOKEN` or
    `--token T`), every route but `/health` needs `Authorization: Bearer T` (401 with
    `WWW-Authenticate: Bearer` otherwise). Without a token no route needs it, the server binds
    only a loopback address (another needs `--insecure`) and answers only requests whose
    `Host` names its address (421 otherwise, against DNS rebinding).

    HTTP limits (server options, docs/reliability.md): only `POST /jobs` and `POST /sweeps`
    take a body (at most `--max-body-bytes`, 1 MiB, chunked too); a body on any other request
    is refused unread (400 `body-not-allowed`, or 405 where the method is not allowed) and the
    connection closed. Request line and headers at most `--max-header-bytes` (431). A request
    whose headers have arrived waits for one of `--http-threads` workers in a queue of
    `--http-queue`; when that is full, 503 with `Retry-After`. Idle keep-alive connections
    (closed after `--keep-alive-ms`) and requests still arriving hold no worker; a request's
    headers and body must arrive within `--read-timeout-ms`. One byte range or none (416).
    List parameters (`channels`) are de-duplicated and hold at most `--max-list-items` names.
servers:
  - url: http://127.0.0.1:8080
    description: a local server (sandpile-server --port 8080)
tags:
  - name: jobs
    description: Submit, list, inspect and dismiss jobs.
  - name: outputs
    description: What a successful job produced.
  - name: sweeps
    description: Parameter sweeps (grid x replicas), their progress, pooled results and plots.
  - name: service
    description: Health and metrics of the server.
  - name: ui
    description: The browser view (docs/ui.md), served by the server itself; its pages hold no data and need no token.
security:
  - bearerAuth: []

paths:
  /health:
    get:
      tags: [service]
      operationId: getHealth
      summary: Liveness check, and the storage's health
      description: |
        Always open, also when the server has a token. 200 whenever the server serves;
        `status` is `degraded` while a place the server writes cannot take writes (its
        `storage` lists each: the store, whose writes the jobs wait for, or the pile cache,
        which only costs a rebuild), with the first failure's reason, since when and for how
        long; `ok` again within seconds of a write succeeding (docs/reliability.md "Storage
        faults").
      security: []
      responses:
        "200":
          description: The server is serving; ok or degraded.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Health"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /metrics:
    get:
      tags: [service]
      operationId: getMetrics
      summary: Prometheus metrics
      description: |
        Prometheus text exposition format 0.0.4: `sandpile_jobs{status="..."}` (gauge, one
        line per status), `sandpile_simulated_steps_total` (counter, time steps simulated by
        this server process) and `sandpile_busy_workers` (gauge); the storage
        (docs/reliability.md "Storage faults"): `sandpile_storage_degraded{place="store"|"pile_cache"}`
        (gauge, 1 while its writes fail), `sandpile_storage_errors_total{place=...}` (counter,
        failed writes), `sandpile_store_bytes` (gauge, the database and its write-ahead log on
        disk), `sandpile_store_used_bytes` (gauge, the pages in use: what `--max-store-mib` is
        held against and DELETE /jobs/{jobId}/outputs brings down) and
        `sandpile_store_limit_bytes` (gauge, `--max-store-mib`); each with `# HELP` and `# TYPE`
        lines.
      responses:
        "200":
          description: The metrics.
          content:
            text/plain:
              schema:
                type: string
              example: |
                # HELP sandpile_jobs Jobs in the store by status.
                # TYPE sandpile_jobs gauge
                sandpile_jobs{status="accepted"} 0
                sandpile_jobs{status="running"} 1
                sandpile_jobs{status="successful"} 3
                sandpile_jobs{status="failed"} 0
                sandpile_jobs{status="dismissed"} 1
                # HELP sandpile_simulated_steps_total Time steps simulated by this server process.
                # TYPE sandpile_simulated_steps_total counter
                sandpile_simulated_steps_total 105000
                # HELP sandpile_busy_workers Job workers running a job now.
                # TYPE sandpile_busy_workers gauge
                sandpile_busy_workers 1
                # HELP sandpile_storage_degraded 1 while writes to the place fail (an episode), else 0.
                # TYPE sandpile_storage_degraded gauge
                sandpile_storage_degraded{place="store"} 0
                sandpile_storage_degraded{place="pile_cache"} 0
                # HELP sandpile_storage_errors_total Writes that failed for want of storage (full, I/O error, read-only, no permission).
                # TYPE sandpile_storage_errors_total counter
                sandpile_storage_errors_total{place="store"} 0
                sandpile_storage_errors_total{place="pile_cache"} 0
                # HELP sandpile_store_bytes Bytes the store takes on its disk (database and write-ahead log).
                # TYPE sandpile_store_bytes gauge
                sandpile_store_bytes 4325376
                # HELP sandpile_store_used_bytes Bytes of the store's pages in use (what deleting a job's outputs brings down).
                # TYPE sandpile_store_used_bytes gauge
                sandpile_store_used_bytes 3907584
                # HELP sandpile_store_limit_bytes New work is refused (507) from this sandpile_store_used_bytes on (--max-store-mib).
                # TYPE sandpile_store_limit_bytes gauge
                sandpile_store_limit_bytes 17179869184
        "401":
          $ref: "#/components/responses/Unauthorized"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
  /openapi.yaml:
    get:
      tags: [service]
      operationId: getOpenApiDocument
      summary: This contract
      description: |
        This OpenAPI document, as built into the server (api/openapi.yaml of its version), for
        code generators and API browsers.
      responses:
        "200":
          description: The OpenAPI document.
          content:
            application/yaml:
              schema:
                type: string
        "401":
          $ref: "#/components/responses/Unauthorized"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /:
    get:
      tags: [ui]
      operationId: getLandingPage
      summary: Landing page
      description: |
        An HTML page that links to the browser view (/ui/), the API and /health. No token needed.
      security: []
      responses:
        "200":
          description: The document; with the browser view's headers (Content-Security-Policy and the rest).
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/UiContentSecurityPolicy"
          content:
            text/html:
              schema:
                type: string
        "404":
          $ref: "#/components/responses/NotFound"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /ui:
    get:
      tags: [ui]
      operationId: getUiJobList
      summary: "Browser view: jobs and sweeps"
      description: |
        Also at /ui/ (where the landing page links). Jobs and sweeps newest first with status,
        progress and ETA, filtered by `?status=`.
        The same HTML shell as every page of the view: it holds no data, so it needs no token.
        Its one script (/ui/app.js) asks the API for what the page shows, with the token (when
        the server has one) from sessionStorage in the Authorization header; docs/ui.md.
      security: []
      responses:
        "200":
          description: The document; with the browser view's headers (Content-Security-Policy and the rest).
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/UiContentSecurityPolicy"
          content:
            text/html:
              schema:
                type: string
        "404":
          $ref: "#/components/responses/NotFound"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /ui/submit:
    get:
      tags: [ui]
      operationId: getUiSubmit
      summary: "Browser view: submit a job or a sweep"
      description: |
        Paste a spec or a sweep request, or start from one of api/examples/; the server's field errors are listed.
        The same HTML shell as every page of the view: it holds no data, so it needs no token.
        Its one script (/ui/app.js) asks the API for what the page shows, with the token (when
        the server has one) from sessionStorage in the Authorization header; docs/ui.md.
      security: []
      responses:
        "200":
          description: The document; with the browser view's headers (Content-Security-Policy and the rest).
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/UiContentSecurityPolicy"
          content:
            text/html:
              schema:
                type: string
        "404":
          $ref: "#/components/responses/NotFound"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /ui/jobs/{jobId}:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [ui]
      operationId: getUiJob
      summary: "Browser view: one job"
      description: |
        The spec, live status, progress and ETA, the results, the plots, a download link for each output, cancel.
        The same HTML shell as every page of the view: it holds no data, so it needs no token.
        Its one script (/ui/app.js) asks the API for what the page shows, with the token (when
        the server has one) from sessionStorage in the Authorization header; docs/ui.md.
      security: []
      responses:
        "200":
          description: The document; with the browser view's headers (Content-Security-Policy and the rest).
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/UiContentSecurityPolicy"
          content:
            text/html:
              schema:
                type: string
        "404":
          $ref: "#/components/responses/NotFound"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /ui/sweeps/{sweepId}:
    parameters:
      - $ref: "#/components/parameters/SweepId"
    get:
      tags: [ui]
      operationId: getUiSweep
      summary: "Browser view: one sweep"
      description: |
        The grid with its pooled rows, the alpha(T) and alpha(T/T*) plots, the children, cancel.
        The same HTML shell as every page of the view: it holds no data, so it needs no token.
        Its one script (/ui/app.js) asks the API for what the page shows, with the token (when
        the server has one) from sessionStorage in the Authorization header; docs/ui.md.
      security: []
      responses:
        "200":
          description: The document; with the browser view's headers (Content-Security-Policy and the rest).
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/UiContentSecurityPolicy"
          content:
            text/html:
              schema:
                type: string
        "404":
          $ref: "#/components/responses/NotFound"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /ui/app.js:
    get:
      tags: [ui]
      operationId: getUiScript
      summary: The browser view's script
      description: |
        The one script of the view (no inline script, no eval). No token needed.
      security: []
      responses:
        "200":
          description: The document; with the browser view's headers (Content-Security-Policy and the rest).
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/UiContentSecurityPolicy"
          content:
            text/javascript:
              schema:
                type: string
        "404":
          $ref: "#/components/responses/NotFound"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /ui/app.css:
    get:
      tags: [ui]
      operationId: getUiStyleSheet
      summary: The browser view's style sheet
      description: |
        No token needed.
      security: []
      responses:
        "200":
          description: The document; with the browser view's headers (Content-Security-Policy and the rest).
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/UiContentSecurityPolicy"
          content:
            text/css:
              schema:
                type: string
        "404":
          $ref: "#/components/responses/NotFound"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /ui/favicon.svg:
    get:
      tags: [ui]
      operationId: getUiIcon
      summary: The browser view's icon
      description: |
        No token needed.
      security: []
      responses:
        "200":
          description: The document; with the browser view's headers (Content-Security-Policy and the rest).
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/UiContentSecurityPolicy"
          content:
            image/svg+xml:
              schema:
                type: string
        "404":
          $ref: "#/components/responses/NotFound"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /ui/examples.json:
    get:
      tags: [ui]
      operationId: getUiExamples
      summary: The examples of api/examples/, embedded
      description: |
        An object from each file name of api/examples/ to its JSON document, for the submit page. No token needed.
      security: []
      responses:
        "200":
          description: The document; with the browser view's headers (Content-Security-Policy and the rest).
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/UiContentSecurityPolicy"
          content:
            application/json:
              schema:
                type: object
        "404":
          $ref: "#/components/responses/NotFound"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /jobs:
    post:
      tags: [jobs]
      operationId: createJob
      summary: Submit a job
      description: |
        The body is a job spec; every field is optional and takes the default of the schema.
        The spec is validated in full (every error reported with its field path; at most 100
        listed, then one saying how many more) and checked against the server's resource
        caps, estimated from the spec alone by the cost model (engine
        `sandpile/cost_model.h`, docs/reliability.md "Input limits"): the peak particles (the initial
        pile's lattice sites of the 2D heap or 3D cone over the table, the table's disks or
        rim spheres, the fed particles) at most `--max-particles` (default 1e6), the
        particle-steps (settle + transient + run) at most `--max-particle-steps` (default
        2e12), the peak memory at most `--max-job-memory` (default 4096 MiB), the values of the
        kinetic-energy profile (samples x bins, `observables.kinetic_energy_profile`) at most
        `--max-profile-values` (default 5e7). Then the queue:
        at most `--max-queued-jobs` (default 20000) accepted jobs not yet started, or 503
        `queue-full` with Retry-After. The job is stored in its canonical form (every field
        present).

        Then the storage: while the store cannot write (disk full, read-only, I/O errors), or
        holds `--max-store-mib` of data, or its filesystem has under `--min-free-mib` free, 507
        `insufficient-storage` with Retry-After, and nothing is stored; jobs already accepted
        wait and go on by themselves once it can.

        Order of the checks: token (401), a body length at all (411), body size (413, also
        for chunked uploads), content type (415), Idempotency-Key (400), JSON syntax (400),
        spec (422), resource caps (422), queue (503), storage (507).
      parameters:
        - $ref: "#/components/parameters/IdempotencyKey"
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: "./job-spec.schema.json"
            example:
              scene:
                table_width: 20
                feed:
                  interval: 5
              run:
                duration: 30
                transient: 5
              analysis:
                spectrum:
                  segment_length: 10
                fit:
                  f_lo: 0.15
                  f_hi: 2
      responses:
        "201":
          description: The job was created and queued.
          headers:
            Location:
              $ref: "#/components/headers/Location"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/StatusInfo"
        "200":
          description: The Idempotency-Key was already used for this spec; the job created then.
          headers:
            Location:
              $ref: "#/components/headers/Location"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/StatusInfo"
        "400":
          description: Malformed JSON (`malformed-json`, with the parser's error in `errors`) or a bad Idempotency-Key (`invalid-parameter`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
              example:
                type: https://sandpile.example/problems/malformed-json
                title: Malformed JSON
                status: 400
                detail: "the request body is not valid JSON: malformed JSON at byte 10: ..."
                errors:
                  - path: ""
                    value: "malformed JSON at byte 10: ..."
                    allowed: JSON text (RFC 8259)
        "401":
          $ref: "#/components/responses/Unauthorized"
        "411":
          $ref: "#/components/responses/LengthRequired"
        "413":
          $ref: "#/components/responses/PayloadTooLarge"
        "415":
          description: The body is not `application/json` (`unsupported-media-type`).
          headers:
            Accept-Post:
              description: The media type accepted, application/json.
              schema:
                type: string
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "422":
          description: |
            The spec is not valid (`validation`: wrong types, unknown or duplicate fields,
            out-of-range values; every one in `errors`), exceeds a resource cap
            (`resource-cap`: `errors` names the spec field that drives each cap exceeded,
            its value with the estimate, and the cap with its server option; `cost` is the
            whole estimate, `caps` the three caps; `estimate` and `cap` are the particle-steps
            and their cap, `particles` and `steps` the estimate's peak particles and steps), or
            the Idempotency-Key was used before for another spec (`idempotency-key-reused`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
              examples:
                validation:
                  summary: An invalid spec
                  value:
                    type: https://sandpile.example/problems/validation
                    title: Invalid job spec
                    status: 422
                    detail: the job spec has 1 error; each names its field path, the value given and what is allowed
                    errors:
                      - path: run.dt
                        value: "5"
                        allowed: "[1e-06, 0.1]"
                resourceCap:
                  summary: A job over the resource caps (a 3D plate of 2000)
                  value:
                    type: https://sandpile.example/problems/resource-cap
                    title: Job exceeds the resource cap
                    status: 422
                    detail: "the job exceeds this server's resource caps (estimated from the spec alone, sandpile/cost_model.h): scene.table_width = 2000 (3D): an estimated 1180881985 particles (1180874135 pile + 7850 table + 0 fed particles): at most 1e+06 particles per job (server option --max-particles): ..."
                    errors:
                      - path: scene.table_width
                        value: "2000 (3D): an estimated 1180881985 particles (1180874135 pile + 7850 table + 0 fed particles)"
                        allowed: "at most 1e+06 particles per job (server option --max-particles): more would not fit this server's memory and time per job; a smaller table_width, a shorter run or a longer feed.interval bring it down"
                      - path: run.duration
                        value: "1: an estimated 178313179735000 particle-steps (150000 settle steps x 1180881985 pile and table particles + 1000 steps of run.transient + run.duration at run.dt = 0.001 x 1180881985 particles on average)"
                        allowed: "at most 2e+12 particle-steps per job (server option --max-particle-steps): the job's CPU time is particle-steps / rate"
                      - path: scene.table_width
                        value: "2000: an estimated peak memory of 1414510 MiB (particles 1414478 MiB for 1180881985 particles, series 0 MiB for 10 samples x 7 channels, analysis 0 MiB)"
                        allowed: "at most 4096 MiB per job (server option --max-job-memory): the workers share this machine's memory"
                    cost: {pile_particles: 1180874135, table_particles: 7850, walls: 1, fed_particles: 0, peak_particles: 1180881985, settle_steps: 150000, run_steps: 1000, steps: 151000, particle_steps: 178313179735000, samples: 10, channels: 7, fft_samples: 0, profile_bins: 0, profile_values: 0, particle_bytes: 1483187773160, series_bytes: 1680, analysis_bytes: 0, memory_bytes: 1483221329272}
                    caps: {max_particles: 1000000, max_particle_steps: 2.0e+12, max_memory_bytes: 4294967296, max_profile_values: 5.0e+7}
                    estimate: 178313179735000
                    cap: 2.0e+12
                    particles: 1180881985
                    steps: 151000
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
        "507":
          $ref: "#/components/responses/InsufficientStorage"
    get:
      tags: [jobs]
      operationId: listJobs
      summary: List jobs
      description: Jobs in creation order, one page at a time; follow the `next` link for more.
      parameters:
        - name: status
          in: query
          description: Only jobs with this status.
          schema:
            $ref: "#/components/schemas/JobStatus"
        - name: sweep
          in: query
          description: |
            Only the child jobs of this sweep (its `sweepID`), in the sweep's order (point-major,
            replica-minor). An id that is not a sweep of this server is a 400
            (`invalid-parameter`, `parameter` sweep).
          schema:
            type: string
            pattern: "^[0-9a-f]{32}$"
        - name: limit
          in: query
          description: Jobs per page.
          schema:
            type: integer
            minimum: 1
            maximum: 100
            default: 20
        - name: cursor
          in: query
          description: Opaque; from the `next` link of the previous page.
          schema:
            type: string
      responses:
        "200":
          description: One page of jobs.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/JobList"
        "400":
          $ref: "#/components/responses/InvalidParameter"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /jobs/{jobId}:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [jobs]
      operationId: getJob
      summary: Status of a job
      responses:
        "200":
          description: The job's status document.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/StatusInfo"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/NotFound"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
    delete:
      tags: [jobs]
      operationId: dismissJob
      summary: Dismiss a job
      description: A queued job never starts; a running one stops within a second. Its outputs are never stored.
      responses:
        "200":
          description: The job is dismissed; its status document.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/StatusInfo"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/NotFound"
        "409":
          description: The job is already successful, failed or dismissed (`job-final`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
        "507":
          $ref: "#/components/responses/InsufficientStorage"

  /jobs/{jobId}/results:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [outputs]
      operationId: getResults
      summary: Results of a successful job
      responses:
        "200":
          description: results.json of the job (docs/analysis.md).
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Results"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/NotFound"
        "409":
          $ref: "#/components/responses/NotSuccessful"
        "416":
          $ref: "#/components/responses/RangeNotSatisfiable"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /jobs/{jobId}/outputs:
    parameters:
      - $ref: "#/components/parameters/JobId"
    delete:
      tags: [outputs]
      operationId: deleteJobOutputs
      summary: Delete a finished job's data
      description: |
        Reclaims the store's space: deletes the series, results and spectrum of a successful,
        failed or dismissed job (a failed or dismissed one keeps none already). The job, its
        status and its history stay; its message ends with "outputs deleted at TIME", and its
        outputs answer 404 from then on. The pages freed are reused by the store for new data
        (`sandpile_store_used_bytes` falls; the file keeps its size). DELETE /jobs/{jobId} of a
        finished job deletes nothing (409 `job-final`): it dismisses jobs not yet final.
      responses:
        "200":
          description: The data is deleted.
          content:
            application/json:
              schema:
                type: object
                required: [jobID, status, message, store_used_bytes]
                properties:
                  jobID:
                    type: string
                  status:
                    $ref: "#/components/schemas/JobStatus"
                  message:
                    type: string
                  store_used_bytes:
                    type: integer
                    description: sandpile_store_used_bytes after the deletion.
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/NotFound"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "409":
          description: The job is accepted or running (`job-not-ready`); dismiss it first.
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
        "507":
          $ref: "#/components/responses/InsufficientStorage"

  /jobs/{jobId}/spec:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [jobs]
      operationId: getJobSpec
      summary: The job's spec as the server holds it
      description: |
        The canonical job spec stored with the job, every default filled in: available from
        acceptance on (results.json carries it too, but only once the job succeeded).
      responses:
        "200":
          description: The job spec (api/job-spec.schema.json).
          content:
            application/json:
              schema:
                type: object
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/NotFound"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /jobs/{jobId}/series:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [outputs]
      operationId: getSeries
      summary: Sampled time series of a successful job
      description: |
        CSV (the default) is streamed: a first line `# units: t=sqrt(d/g) x_top=d ...`, a
        header line with the channel names, then one row per sample with every number
        written with 17 significant digits (`%.17g`), so that it reads back as the same
        double. JSON gives the same numbers as arrays, one per channel.
      parameters:
        - name: channels
          in: query
          description: |
            Comma-separated channel names, in the order wanted; all channels when absent. A
            name given more than once is sent once (where first given); at most
            `--max-list-items` names (16 by default), else 400 `invalid-parameter` with `limit`.
            The kinetic-energy profile's columns (`ke_bin_0`, ...; `observables.kinetic_energy_profile`)
            are not channels here: `/jobs/{jobId}/kinetic-energy` serves them.
          schema:
            type: string
          example: t,x_top
        - $ref: "#/components/parameters/Format"
        - $ref: "#/components/parameters/Units"
      responses:
        "200":
          description: The series.
          content:
            text/csv:
              schema:
                type: string
              example: |
                # units: t=sqrt(d/g) x_top=d
                t,x_top
                5.1000000000000005,0.022152601840230844
                5.2000000000000002,0.022152601840230844
            application/json:
              schema:
                $ref: "#/components/schemas/SeriesDocument"
        "400":
          description: An unknown channel (`invalid-parameter`, the channels there are in `available`) or format.
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/NotFound"
        "409":
          $ref: "#/components/responses/NotSuccessful"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /jobs/{jobId}/spectrum:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [outputs]
      operationId: getSpectrum
      summary: Averaged periodograms of a successful job
      description: |
        CSV columns f, S_x_top, S_x_top_stderr, S_x_top_fit, S_K, S_K_stderr, S_K_fit under a
        `# units:` line (docs/analysis.md); JSON holds the same.
      parameters:
        - $ref: "#/components/parameters/Format"
        - $ref: "#/components/parameters/Units"
      responses:
        "200":
          description: The spectrum.
          content:
            text/csv:
              schema:
                type: string
            application/json:
              schema:
                type: object
        "400":
          $ref: "#/components/responses/InvalidParameter"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          description: No such job, or no spectrum was computed for it (analysis disabled, or a series shorter than one spectrum segment) (`not-found`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "409":
          $ref: "#/components/responses/NotSuccessful"
        "416":
          $ref: "#/components/responses/RangeNotSatisfiable"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
  /jobs/{jobId}/spectrum.svg:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [outputs]
      operationId: getSpectrumPlot
      summary: Plot of the spectrum of x_top as SVG
      description: |
        A log-log plot of the averaged periodogram S(f) of x_top with its standard-error band,
        the fitted power law over the fit range (shaded) and the exponent alpha with its
        standard error (from the results' `alpha`) in the legend. Axes carry labels and units
        and log ticks. A standalone SVG 1.1 document.
      responses:
        "200":
          description: The plot.
          content:
            image/svg+xml:
              schema:
                type: string
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          description: No such job, or no spectrum of x_top was computed for it (`not-found`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "409":
          $ref: "#/components/responses/NotSuccessful"
        "416":
          $ref: "#/components/responses/RangeNotSatisfiable"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
  /jobs/{jobId}/series.svg:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [outputs]
      operationId: getSeriesPlot
      summary: Plot of one channel of the time series as SVG
      description: |
        One channel against t. A long series is downsampled to the minimum and maximum of
        each pixel column (at most about 1,400 points), so that the plot stays small and
        keeps every extreme. A standalone SVG 1.1 document.
      parameters:
        - name: channel
          in: query
          description: The channel to plot.
          schema:
            type: string
            default: x_top
          example: x_top
      responses:
        "200":
          description: The plot.
          content:
            image/svg+xml:
              schema:
                type: string
        "400":
          description: An unknown channel (`invalid-parameter`, the channels there are in `available`), or channel given twice.
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/NotFound"
        "409":
          $ref: "#/components/responses/NotSuccessful"
        "416":
          $ref: "#/components/responses/RangeNotSatisfiable"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /jobs/{jobId}/kinetic-energy:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [outputs]
      operationId: getKineticEnergyProfile
      summary: The kinetic-energy time-space profile of a successful job as CSV
      description: |
        The profile of a job run with `observables.kinetic_energy_profile` true (2D; the
        paper's Fig. ts): at every sample, the kinetic energy (translational + rotational) of
        the mobile particles in each x bin of width `observables.kinetic_energy_bin` over the
        table [-w/2, w/2] (the last bin ends at w/2). Particles with |x| > w/2 are in no bin, so
        a row sums to the `kinetic_energy` channel less the particles off the table. Streamed:
        a first line starting `# kinetic-energy profile:` saying what the numbers are and their
        units, a header line `t` and the bin centres x [d] (shortest round-trip decimals), then
        one row per sample: t [sqrt(d/g)] and each bin's energy [m g d], `%.17g`.
      parameters:
        - $ref: "#/components/parameters/Units"
      responses:
        "200":
          description: The profile.
          content:
            text/csv:
              schema:
                type: string
              example: |
                # kinetic-energy profile: t [sqrt(d/g)], then per x bin the kinetic energy (translational + rotational) [m g d] of the mobile particles in it; the header names each bin by its centre x [d]; bins of width 3 over the table [-4, 4], the last ending at 4; particles with |x| > 4 are in no bin
                t,-2.5,0.5,3
                0.050000000000000003,0.00061004532868497879,0.0091437152430260352,9.6141318361354802e-05
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          description: No such job, or a job run without `observables.kinetic_energy_profile` (`not-found`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "409":
          $ref: "#/components/responses/NotSuccessful"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
  /jobs/{jobId}/mode-memory:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [outputs]
      operationId: getModeMemoryTables
      summary: The mode-memory tables (paper Tables SM1 and SM2) of a successful job as CSV
      description: |
        For a job run with `scene.feed.pauses.enabled` (2D; the paper's section 4.3 and
        docs/analysis.md "Mode memory"): the mode after each restart against the mode before
        its stop, over the counted cycles. Rows: table SM1 (before L or R; after the same mode,
        C, or the contrary one) and SM2 (before C; after C, or L or R), each with its count, the
        total of its table, fraction = count / total [1] and the binomial standard error
        sqrt(fraction (1 - fraction) / total) [1]; fraction and stderr are empty when the total
        is 0. The same numbers are results.json's `mode_memory` (`before_LR`, `before_C`).
        Then the same two tables in the other reading, `SM1 centred` and `SM2 centred`: the
        modes at the stop and restart samples themselves, each window centred there (half of
        it in the pause), over the cycles whose pause ended at k_star and whose windows lie in
        the series (results.json `mode_memory.centred`); a job stored before this reading was
        added has only the first two tables.
      parameters:
        - $ref: "#/components/parameters/Units"
      responses:
        "200":
          description: The two tables.
          content:
            text/csv:
              schema:
                type: string
              example: |
                # mode memory (paper section 4.3): the mode after the restart against the mode before the stop; fraction = count / total [1], stderr = sqrt(fraction (1 - fraction) / total) [1]
                table,before,after,count,total,fraction,stderr
                SM1,L or R,same,81,139,0.58273381294964033,0.041824841693621544
                SM1,L or R,C,55,139,0.39568345323741005,0.041476183516275265
                SM1,L or R,contrary,3,139,0.021582733812949641,0.012325594653189801
                SM2,C,C,152,211,0.72037914691943128,0.030897555203447166
                SM2,C,L or R,59,211,0.27962085308056872,0.030897555203447166
                SM1 centred,L or R,same,6,11,0.5454545454545454,0.150131422517231
                SM1 centred,L or R,C,5,11,0.45454545454545453,0.150131422517231
                SM1 centred,L or R,contrary,0,11,0.0,0.0
                SM2 centred,C,C,7,10,0.7,0.14491376746189438
                SM2 centred,C,L or R,3,10,0.3,0.14491376746189438
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          description: No such job, or a job run without `scene.feed.pauses.enabled`, or one whose analysis did not compute the tables (its `analysis_messages` say why) (`not-found`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "409":
          $ref: "#/components/responses/NotSuccessful"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
  /jobs/{jobId}/mode-memory-cycles:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [outputs]
      operationId: getModeMemoryCycles
      summary: The mode-memory experiment's stop/restart cycles of a successful job as CSV
      description: |
        One row per stop of a job run with `scene.feed.pauses.enabled`, in time order: the stop
        time (the first paused sample) and the restart time (the first fed sample after the
        pause) [sqrt(d/g)], the pause [sqrt(d/g)], the modes before and after (L, R, C, or
        empty when the window is not whole and fed), the status, and the modes of the centred
        reading at the stop and restart samples (empty when the window is not inside the
        series, or for a job stored before that reading was added). Status: `counted` (in the tables),
        `censored` (the pause reached `max_pause` before k_l, k_r fell to k_star), `incomplete`
        (a window cut by the series' ends), `unfinished` (the series ends inside the pause;
        restart time and pause empty).
      parameters:
        - $ref: "#/components/parameters/Units"
      responses:
        "200":
          description: The cycles.
          content:
            text/csv:
              schema:
                type: string
              example: |
                # units: cycle=1 stop_time=sqrt(d/g) restart_time=sqrt(d/g) pause=sqrt(d/g) mode_before=- mode_after=- status=- mode_before_centred=- mode_after_centred=-
                cycle,stop_time,restart_time,pause,mode_before,mode_after,status,mode_before_centred,mode_after_centred
                0,3.3999999999999999,5.75,2.3500000000000001,C,C,counted,R,C
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          description: No such job, or a job run without `scene.feed.pauses.enabled`, or one whose analysis did not compute the tables (its `analysis_messages` say why) (`not-found`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "409":
          $ref: "#/components/responses/NotSuccessful"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
  /jobs/{jobId}/kinetic-energy.svg:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [outputs]
      operationId: getKineticEnergyPlot
      summary: The kinetic-energy time-space profile as a grey-scale heat map (SVG)
      description: |
        The profile of `/jobs/{jobId}/kinetic-energy` drawn as the paper's Fig. ts: time t along
        the horizontal axis, x up the vertical one (the left slope in the lower half), white
        for 0 and darker for more energy up to black at the largest value of the plot. At most
        600 time columns, each the mean of its samples over time, and 400 x rows (adjacent bins
        summed when there are more); the scale bar gives the range. A standalone SVG 1.1 document.
      parameters:
        - name: scale
          in: query
          description: The grey scale, `linear` (0 white) or `log` (white at or below `decades` decades under the largest value).
          schema:
            type: string
            enum: [linear, log]
            default: linear
        - name: decades
          in: query
          description: With `scale=log`, the decades below the largest value the grey scale spans, 1 to 12.
          schema:
            type: integer
            minimum: 1
            maximum: 12
            default: 4
      responses:
        "200":
          description: The plot.
          content:
            image/svg+xml:
              schema:
                type: string
        "400":
          description: A `scale` other than linear or log, `decades` not an integer from 1 to 12, or a parameter given twice (`invalid-parameter`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          description: No such job, or a job run without `observables.kinetic_energy_profile` (`not-found`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "409":
          $ref: "#/components/responses/NotSuccessful"
        "416":
          $ref: "#/components/responses/RangeNotSatisfiable"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /sweeps:
    post:
      tags: [sweeps]
      operationId: createSweep
      summary: Submit a parameter sweep
      description: |
        The body is a sweep request (`api/sweep.schema.json`): a base job spec, a grid of
        values for named job-spec fields (1 to 8 axes of 1 to 1000 values each) and a number
        of replicas per grid point (1 to 1000, at most 10000 children in all). The grid points
        are the Cartesian product of the axes, the last axis varying fastest; every point runs
        `replicas` child jobs. Replica r of a point runs with a `run.seed` derived from the
        base spec's `run.seed`, the point's values and r: distinct for every child, and the
        same for the same request, so a re-submitted sweep (or the same sweep run locally and
        on SLURM) gives bit-identical children.

        **Validated as a whole, before anything is queued.** The base spec and every child
        spec are checked; a single error anywhere refuses the whole sweep (422
        `sweep-validation`) and nothing is stored. Every error is in `errors` with its path as
        the request spells it: a grid value as `grid[i].values[j]` (with the child-spec
        field's own allowed range), the base spec's errors once as `base.<path>` (e.g.
        `base.run.dt`), an error that only a combination of values makes as
        `grid point {"field": value, ...}: <path>`, and the request's own structure as `grid`,
        `grid[i].field`, `replicas` or `executor`. `run.seed` may not be a grid field (each
        replica has its own seed: set `replicas`).

        **Cost estimate and cap.** Each child's cost is estimated from its spec alone by the
        cost model of POST /jobs (docs/reliability.md "Input limits"): settle steps
        (`scene.pile.settle_time` / `run.dt`, when `scene.initial_pile`) x (initial pile +
        table particles) + run steps ((`run.transient` + `run.duration`) / `run.dt`) x (initial
        pile + table + half the fed particles), the initial pile being the lattice fill of the
        2D heap or 3D cone. Each child must be within the per-job caps of POST /jobs (422
        `resource-cap`, its `errors` paths prefixed with the grid point), and the children
        together within `--max-queued-jobs` (503 `queue-full`; not for a dry run). The sweep's `cpu_seconds` = the
        children's particle-steps / `rate`, where `rate` is the median particle-steps per
        second of one worker over the last (up to 20) jobs this server ran that neither sleep nor
        freeze, or `--sweep-rate`
        (default 1e7) until the server has timed a job of its own (`rate_source` says which);
        `wall_seconds` = max(`cpu_seconds` / workers, the longest child). A sweep over
        `--max-sweep-cpu-hours` (default 48) CPU hours is refused (422 `resource-cap` with the
        whole estimate in `sweep_estimate` and the cap in `cap_cpu_hours`), whatever its
        executor. `?dry_run=true` answers the plan and its estimate (200) and stores nothing.

        **Fair scheduling.** The children of a local sweep are queued at once, but the
        server's workers take jobs round robin across groups: each sweep is one group (its
        children in order), each single job (`POST /jobs`) a group of its own, so a large
        sweep does not starve jobs or sweeps submitted after it.

        **Executor external.** With `"executor": "external"` the children are stored but not
        run by this server: `sandpile-sweep export --db DB --sweep ID --dir DIR` writes them as
        a SLURM job array (one task per child, running `sandpile-run`; the children are then
        marked running), `sbatch DIR/sweep.sbatch` submits it, and `sandpile-sweep import --db
        DB --dir DIR` stores every finished task's outputs in its child job (run it again for
        the tasks still running). See docs/sweeps.md. Its `eta_seconds` is null.

        Order of the checks: token (401), a body length at all (411), body size (413, also
        for chunked uploads), content type (415), Idempotency-Key (400), `dry_run` (400), JSON
        syntax (400: also a number that overflows a double, such as 1e400, as for POST /jobs),
        nesting deeper than 32 (422 `sweep-validation`), the request and every child (422
        `sweep-validation`), the per-job caps (422), the CPU-hour cap (422), the queue bound
        (503 `queue-full`), then the Idempotency-Key's earlier request (200 or 422
        `idempotency-key-reused`).
      parameters:
        - name: dry_run
          in: query
          description: true validates and costs the sweep and answers its plan (200) without storing or queueing anything.
          schema:
            type: boolean
            default: false
        - $ref: "#/components/parameters/SweepIdempotencyKey"
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: "./sweep.schema.json"
            example:
              base:
                scene:
                  table_width: 20
                run:
                  duration: 10000
                  transient: 2000
                  sample_interval: 0.1
                  seed: 20
                analysis:
                  spectrum:
                    segment_length: 10000
                  fit:
                    f_lo: 0.0005
                    f_hi: 0.01
              grid:
                - field: scene.feed.interval
                  values: [1, 2, 5, 10, 20, 40, 80]
              replicas: 10
              executor: local
      responses:
        "201":
          description: The sweep and all its children were created (in one transaction); a local sweep's children are queued.
          headers:
            Location:
              $ref: "#/components/headers/SweepLocation"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SweepStatus"
        "200":
          description: |
            A dry run (`?dry_run=true`): the plan and its estimate, nothing stored
            (`SweepDryRun`). Or the Idempotency-Key was already used for this request: the
            status of the sweep created then (`SweepStatus`, with `Location`).
          headers:
            Location:
              $ref: "#/components/headers/SweepLocation"
          content:
            application/json:
              schema:
                oneOf:
                  - $ref: "#/components/schemas/SweepDryRun"
                  - $ref: "#/components/schemas/SweepStatus"
              examples:
                dryRun:
                  summary: A dry run of a one-axis sweep
                  value:
                    dry_run: true
                    estimate:
                      children: 4
                      points: 2
                      particle_steps: 5226666.666666666
                      cpu_seconds: 0.5226666666666666
                      cpu_hours: 0.00014518518518518518
                      wall_seconds: 0.2613333333333333
                      workers: 2
                      rate: 1.0e+7
                      rate_source: "default: no job timed on this server yet (--sweep-rate sets it)"
                      formula: "per child (sandpile/cost_model.h): settle steps (scene.pile.settle_time / run.dt) x (initial pile + table particles) + run steps ((run.transient + run.duration) / run.dt) x (initial pile + table + half the fed particles); the initial pile is the lattice fill of the 2D heap or 3D cone over the table; cpu_seconds = particle_steps / rate; wall_seconds = max(cpu_seconds / workers, longest child)"
                    points:
                      - scene.feed.interval: 2
                      - scene.feed.interval: 5
                    children: 4
                    request:
                      base:
                        scene:
                          table_width: 8
                          pile:
                            settle_time: 20
                        run:
                          duration: 40
                          transient: 10
                          seed: 3
                      grid:
                        - field: scene.feed.interval
                          values: [2, 5]
                      replicas: 2
                      executor: local
        "400":
          description: |
            Malformed JSON (`malformed-json`), or a bad Idempotency-Key or `dry_run`
            (`invalid-parameter`, named in `parameter`; also a query parameter given twice).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
              example:
                type: https://sandpile.example/problems/invalid-parameter
                title: Invalid request parameter
                status: 400
                detail: dry_run must be true or false, not 'maybe'
                parameter: dry_run
        "401":
          $ref: "#/components/responses/Unauthorized"
        "411":
          $ref: "#/components/responses/LengthRequired"
        "413":
          $ref: "#/components/responses/PayloadTooLarge"
        "415":
          description: The body is not `application/json` (`unsupported-media-type`).
          headers:
            Accept-Post:
              description: The media type accepted, application/json.
              schema:
                type: string
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "422":
          description: |
            The request or one of its children is not valid (`sweep-validation`: every error
            in `errors`, with its path; nothing was queued), a child is over the per-job cap
            or the sweep over the CPU-hour cap (`resource-cap`), or the Idempotency-Key was
            used before for another request (`idempotency-key-reused`, with that sweep's
            `sweepID`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
              examples:
                sweepValidation:
                  summary: A grid value out of its field's range
                  value:
                    type: https://sandpile.example/problems/sweep-validation
                    title: Invalid sweep request
                    status: 422
                    detail: the sweep has 1 error; nothing was queued. Each names its field path (grid values as grid[i].values[j]), the value given and what is allowed
                    errors:
                      - path: grid[0].values[1]
                        value: "-1"
                        allowed: "(0, 1e+07]"
                seedAxis:
                  summary: run.seed as a grid field
                  value:
                    type: https://sandpile.example/problems/sweep-validation
                    title: Invalid sweep request
                    status: 422
                    detail: the sweep has 1 error; nothing was queued. Each names its field path (grid values as grid[i].values[j]), the value given and what is allowed
                    errors:
                      - path: grid[1].field
                        value: '"run.seed"'
                        allowed: "any job-spec field but run.seed: each replica gets its own seed (set replicas)"
                sweepCap:
                  summary: A sweep over the CPU-hour cap
                  value:
                    type: https://sandpile.example/problems/resource-cap
                    title: Job exceeds the resource cap
                    status: 422
                    detail: "the sweep's estimated cost is 270.9 CPU hours (9.7524e+12 particle-steps in 700 jobs at 1e+07 particle-steps/s), over the cap of 48 CPU hours; nothing was queued. Fewer replicas, points or a shorter run.duration bring it down, or run it on SLURM (executor \"external\") on a server with a higher --max-sweep-cpu-hours"
                    sweep_estimate:
                      children: 700
                      points: 7
                      particle_steps: 9.7524e+12
                      cpu_seconds: 975240
                      cpu_hours: 270.9
                      wall_seconds: 243810
                      workers: 4
                      rate: 1.0e+7
                      rate_source: "default: no job timed on this server yet (--sweep-rate sets it)"
                      formula: "per child (sandpile/cost_model.h): settle steps (scene.pile.settle_time / run.dt) x (initial pile + table particles) + run steps ((run.transient + run.duration) / run.dt) x (initial pile + table + half the fed particles); the initial pile is the lattice fill of the 2D heap or 3D cone over the table; cpu_seconds = particle_steps / rate; wall_seconds = max(cpu_seconds / workers, longest child)"
                    cap_cpu_hours: 48
                jobCap:
                  summary: A grid point over the per-job cap
                  value:
                    type: https://sandpile.example/problems/resource-cap
                    title: Job exceeds the resource cap
                    status: 422
                    detail: "the job exceeds this server's resource caps (estimated from the spec alone, sandpile/cost_model.h): grid point {\"scene.table_width\":400}: scene.table_width = 400 (3D): an estimated 9343817 particles (9342250 pile + 1567 table + 0 fed particles): at most 1e+06 particles per job (server option --max-particles): ..."
                    errors:
                      - path: 'grid point {"scene.table_width":400}: scene.table_width'
                        value: "400 (3D): an estimated 9343817 particles (9342250 pile + 1567 table + 0 fed particles)"
                        allowed: "at most 1e+06 particles per job (server option --max-particles): more would not fit this server's memory and time per job; a smaller table_width, a shorter run or a longer feed.interval bring it down"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
        "507":
          $ref: "#/components/responses/InsufficientStorage"
    get:
      tags: [sweeps]
      operationId: listSweeps
      summary: List sweeps
      description: Sweeps in creation order, one page at a time, each as its status document; follow the `next` link for more.
      parameters:
        - name: limit
          in: query
          description: Sweeps per page.
          schema:
            type: integer
            minimum: 1
            maximum: 100
            default: 20
        - name: cursor
          in: query
          description: Opaque; from the `next` link of the previous page.
          schema:
            type: string
      responses:
        "200":
          description: One page of sweeps.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SweepList"
        "400":
          $ref: "#/components/responses/InvalidParameter"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /sweeps/{sweepId}:
    parameters:
      - $ref: "#/components/parameters/SweepId"
    get:
      tags: [sweeps]
      operationId: getSweep
      summary: Status of a sweep
      description: Counts of its children by status, progress weighted by each child's estimated cost, and an ETA.
      responses:
        "200":
          description: The sweep's status document.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SweepStatus"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/SweepNotFound"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"
    delete:
      tags: [sweeps]
      operationId: dismissSweep
      summary: Dismiss a sweep
      description: |
        Every child not yet finished is dismissed (a queued one never starts, a running one
        stops within a second); the finished ones keep their outputs, and the sweep's results
        keep their rows. The status document says how many were dismissed in
        `children_dismissed`.
      responses:
        "200":
          description: The sweep is dismissed; its status document with `children_dismissed`.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SweepStatus"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/SweepNotFound"
        "409":
          description: The sweep is already successful, failed or dismissed (`job-final`, the sweep's status in `sweep_status`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
              example:
                type: https://sandpile.example/problems/job-final
                title: Job already finished
                status: 409
                detail: sweep is already successful; only a sweep with children still accepted or running can be dismissed
                sweep_status: successful
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /sweeps/{sweepId}/results:
    parameters:
      - $ref: "#/components/parameters/SweepId"
    get:
      tags: [sweeps]
      operationId: getSweepResults
      summary: The sweep's results, one row per grid point
      description: |
        Each point's successful replicas pooled (docs/analysis.md): the spectra averaged over
        every segment of every replica (so alpha and its standard error come from all
        segments at once), the avalanche runs of all replicas pooled into one T_a, f_w and
        the time scales averaged over replicas. Available at any time: a point with replicas
        still running has `complete` false and is pooled from those done so far.

        CSV (the default): a `# units:` line, a header line with one column per axis (its
        field path) then replicas, replicas_successful, complete (1 or 0), alpha,
        alpha_stderr, alpha_segments, alpha_K, alpha_K_stderr, T_a, T_a_stderr, T_a_runs,
        f_w, f_w_stderr, T_s, Ts_over_Ta, T_star, alpha_phi, alpha_phi_stderr, alpha_theta,
        alpha_theta_stderr (these four for 3D scenes; alpha, alpha_K and the avalanche
        columns for 2D), T_star_reference, T_over_T_star (the paper's T* from the point of
        the same other axes at the sweep's `t_star_reference_interval`, default 80, and T / T*;
        T_s, Ts_over_Ta and T_star are the point's own); then one row per point. An empty cell
        is a value not known (null in JSON).
      parameters:
        - $ref: "#/components/parameters/Format"
        - $ref: "#/components/parameters/Units"
      responses:
        "200":
          description: The results table.
          content:
            text/csv:
              schema:
                type: string
              example: |
                # units: T [sqrt(d/g)], w [d]; alpha, alpha_K, alpha_phi, alpha_theta [1]; T_a, T_s, T_star [sqrt(d/g)]; f_w [particles]; Ts_over_Ta [1]; complete: 1 when every replica of the point succeeded; T_s, Ts_over_Ta, T_star from the point's own T_a and f_w; T_star_reference [sqrt(d/g)], the paper's T* = T_a / f_w of the point of the same other axes at scene.feed.interval = 80 (empty when the sweep has none), and T_over_T_star = T / T_star_reference [1]
                scene.feed.interval,replicas,replicas_successful,complete,alpha,alpha_stderr,alpha_segments,alpha_K,alpha_K_stderr,T_a,T_a_stderr,T_a_runs,f_w,f_w_stderr,T_s,Ts_over_Ta,T_star,alpha_phi,alpha_phi_stderr,alpha_theta,alpha_theta_stderr,T_star_reference,T_over_T_star
                2,2,2,1,-1.82,0.11,4,-1.64,0.09,3.1,0.4,12,1.5,0.2,3,0.97,2.07,,,,,1.05,1.91
                80,2,2,1,-1.51,0.12,4,-0.70,0.08,4.4,0.1,40,4.2,0.3,336,76.4,1.05,,,,,1.05,76.4
            application/json:
              schema:
                $ref: "#/components/schemas/SweepResults"
        "400":
          $ref: "#/components/responses/InvalidParameter"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/SweepNotFound"
        "416":
          $ref: "#/components/responses/RangeNotSatisfiable"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /sweeps/{sweepId}/alpha.svg:
    parameters:
      - $ref: "#/components/parameters/SweepId"
    get:
      tags: [sweeps]
      operationId: getSweepAlphaPlot
      summary: Plot of alpha against one axis as SVG
      description: |
        The pooled alpha of x_top (with +- 1 standard error bars) of every grid point against
        the axis `x`, one line per combination of the other axes' values; a log x axis when
        every x value is positive. While the sweep runs the plot is partial and says so. A
        standalone SVG 1.1 document.
      parameters:
        - name: x
          in: query
          description: The axis (a grid field path) on the x axis; scene.feed.interval when it is an axis, else the first axis.
          schema:
            type: string
          example: scene.feed.interval
      responses:
        "200":
          description: The plot.
          content:
            image/svg+xml:
              schema:
                type: string
        "400":
          description: x is not one of the sweep's axes (`invalid-parameter`, the axes in `available`), or x given twice.
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/SweepNotFound"
        "416":
          $ref: "#/components/responses/RangeNotSatisfiable"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

  /sweeps/{sweepId}/alpha-vs-ratio.svg:
    parameters:
      - $ref: "#/components/parameters/SweepId"
    get:
      tags: [sweeps]
      operationId: getSweepRatioPlot
      summary: Plot of alpha against T / T* (the paper's Fig. aTaTs) as SVG
      description: |
        The pooled alpha of x_top (+- 1 standard error) of every grid point against its
        `T_over_T_star` (log x axis): T / T* with the paper's T* = T_a / f(w) of the point with
        the same values of the other axes at the sweep's `t_star_reference_interval` (80 by
        default), one line per combination of the axes other than scene.feed.interval. A line
        without T* (no such point, or it has no T_a or f(w) yet) is not drawn and the note
        under the title names it. With `t_star=point`, against each point's own `Ts_over_Ta`
        (its own T_a and f(w)) instead. A standalone SVG 1.1 document.
      parameters:
        - name: t_star
          in: query
          description: Which T* the x axis uses, `reference` (the paper's, from the reference point) or `point` (each point's own).
          schema:
            type: string
            enum: [reference, point]
            default: reference
      responses:
        "200":
          description: The plot.
          content:
            image/svg+xml:
              schema:
                type: string
        "400":
          description: A `t_star` other than reference or point, or given twice (`invalid-parameter`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "404":
          $ref: "#/components/responses/SweepNotFound"
        "416":
          $ref: "#/components/responses/RangeNotSatisfiable"
        "421":
          $ref: "#/components/responses/Misdirected"
        "431":
          $ref: "#/components/responses/HeadersTooLarge"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Overloaded"

components:
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: The token given to the server with --token (only when it was given one).

  parameters:
    JobId:
      name: jobId
      in: path
      required: true
      description: The job's id, 32 lowercase hexadecimal characters; any other text is a 404.
      schema:
        type: string
        pattern: "^[0-9a-f]{32}$"
    Format:
      name: format
      in: query
      description: csv or json.
      schema:
        type: string
        enum: [csv, json]
        default: csv
    Units:
      name: units
      in: query
      description: |
        For a CSV answer. true: its comment lines first, as every CSV of the service has them
        (line 1 the units line `# units: NAME=UNIT NAME=UNIT ...`, one pair per column in the
        header's order; a unit may hold a space, so a pair ends where the next ` NAME=` begins;
        then any `#` lines of notes), then the header row and the rows. false: the header row
        and the rows alone.
      schema:
        type: boolean
        default: true
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      description: A second POST with the same key and spec returns the job of the first (200) instead of creating one.
      schema:
        type: string
        minLength: 1
        maxLength: 255
    SweepId:
      name: sweepId
      in: path
      required: true
      description: The sweep's id (`sweepID`), 32 lowercase hexadecimal characters; any other text is a 404.
      schema:
        type: string
        pattern: "^[0-9a-f]{32}$"
    SweepIdempotencyKey:
      name: Idempotency-Key
      in: header
      description: A second POST /sweeps with the same key and the same request (compared in canonical form) returns the sweep of the first (200) instead of creating one; with another request it is a 422 (`idempotency-key-reused`). A dry run stores nothing, so it uses no key.
      schema:
        type: string
        minLength: 1
        maxLength: 255

  headers:
    Location:
      description: The new job's status document, /jobs/{jobId}.
      schema:
        type: string
    SweepLocation:
      description: The sweep's status document, /sweeps/{sweepId} (not on a dry run).
      schema:
        type: string
    UiContentSecurityPolicy:
      description: |
        Only the server's own script, style sheet, images (and blob: images: the plots the
        script fetched with the token) and API calls; no inline script or style, no eval, no
        frames, no form posts, no other host.
      schema:
        type: string
      example: "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob:; connect-src 'self'; form-action 'none'; base-uri 'none'; frame-ancestors 'none'"

  responses:
    Unauthorized:
      description: Missing or wrong bearer token (`unauthorized`).
      headers:
        WWW-Authenticate:
          description: Bearer realm="sandpile"
          schema:
            type: string
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    NotFound:
      description: No such job, or an id that is not 32 lowercase hexadecimal characters (`not-found`).
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    NotSuccessful:
      description: |
        The job has no outputs: it is queued or running (`job-not-ready`, e.g. "job is
        running (42 %)"), failed (`job-failed`, naming its message) or was dismissed
        (`job-dismissed`); `job_status` says which.
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
          example:
            type: https://sandpile.example/problems/job-not-ready
            title: Job not finished
            status: 409
            detail: job is running (42 %)
            job_status: running
    SweepNotFound:
      description: No such sweep, or an id that is not 32 lowercase hexadecimal characters (`not-found`).
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    InvalidParameter:
      description: A query parameter is not valid (`invalid-parameter`, named in `parameter`).
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    LengthRequired:
      description: A request body needs a Content-Length or chunked transfer encoding (`length-required`).
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    PayloadTooLarge:
      description: The body is over the server's limit (1 MiB by default), also when it is sent chunked (`payload-too-large`).
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    MethodNotAllowed:
      description: |
        The path exists but not with this method (`method-not-allowed`); `Allow` lists the
        methods it has. Every path answers other methods so.
      headers:
        Allow:
          description: The methods of the path, e.g. GET, POST.
          schema:
            type: string
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    RangeNotSatisfiable:
      description: |
        A `Range: bytes=a-b` (one range) that starts at or past the end of the document
        (`range-not-satisfiable`). One range is served as 206 with `Content-Range`; several
        ranges, another unit or a malformed value are ignored (the whole document, 200); a
        streamed body (series CSV) ignores Range.
      headers:
        Content-Range:
          description: bytes */SIZE, the document's size.
          schema:
            type: string
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    Misdirected:
      description: |
        A server without a token answers only requests whose `Host` names the address it is
        bound to (`misdirected-request`; for a loopback address also localhost, 127.0.0.1 and
        [::1], with the bound port or none): a page elsewhere whose DNS name was rebound to
        this address is refused. `allowed_hosts` lists the names. Not checked with a token.
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    HeadersTooLarge:
      description: |
        The request line and headers together are over `--max-header-bytes` (8192 by
        default) (`headers-too-large`, `limit` in bytes); the connection is closed.
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    Overloaded:
      description: |
        Every HTTP worker is busy and the request queue (`--http-queue`, 64 by default) is
        full, or the server has `--max-connections` open (`overloaded`); retry after
        `Retry-After` seconds. The connection is closed. Also when a sweep's results are
        still being computed after 120 s. On POST /jobs and POST /sweeps also `queue-full`:
        the accepted jobs not yet started, with this request's, would pass the server's
        `--max-queued-jobs` (default 20000); the problem gives `queued`, `adding` and
        `max_queued_jobs`, Retry-After is 60, and nothing was stored.
      headers:
        Retry-After:
          description: Seconds to wait before retrying (`--retry-after`, 1 by default).
          schema:
            type: integer
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    InsufficientStorage:
      description: |
        No new work is accepted now (`insufficient-storage`): the store cannot write (disk or
        quota full, a read-only filesystem, I/O errors; the detail gives SQLite's and the
        system's reason and how long it has lasted), its data is at `--max-store-mib`, or its
        filesystem has less than `--min-free-mib` free. Nothing was stored. Jobs already
        accepted keep their state and go on by themselves once the store writes again
        (docs/reliability.md "Storage faults"); DELETE /jobs/{jobId}/outputs reclaims a finished
        job's data.
      headers:
        Retry-After:
          description: Seconds to wait before retrying (5).
          schema:
            type: integer
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    Internal:
      description: An unexpected error (`internal`); the detail names nothing of it.
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"

  schemas:
    JobStatus:
      type: string
      enum: [accepted, running, successful, failed, dismissed]
      description: accepted (queued), running, and the final states successful, failed and dismissed.

    Link:
      type: object
      required: [href, rel]
      properties:
        href:
          type: string
        rel:
          type: string
        type:
          type: string
        title:
          type: string

    StatusInfo:
      type: object
      description: A job's status, in the vocabulary of OGC API - Processes (statusInfo).
      required: [type, jobID, status, progress, created, updated, message, links]
      properties:
        type:
          type: string
          enum: [process]
        processID:
          type: string
          enum: [sandpile]
        jobID:
          type: string
          pattern: "^[0-9a-f]{32}$"
        status:
          $ref: "#/components/schemas/JobStatus"
        progress:
          type: integer
          minimum: 0
          maximum: 100
          description: Percent of the job's time steps done, rounded down; 100 when successful.
        created:
          type: string
          format: date-time
          description: RFC 3339, UTC.
        started:
          type: [string, "null"]
          format: date-time
          description: RFC 3339, UTC; null until the job starts.
        finished:
          type: [string, "null"]
          format: date-time
          description: RFC 3339, UTC; null until the job is successful, failed or dismissed.
        updated:
          type: string
          format: date-time
          description: RFC 3339, UTC, the last change of status or progress.
        message:
          type: string
        sim_time:
          type: [number, "null"]
          description: Simulated time reached [sqrt(d/g)].
        steps_per_second:
          type: [number, "null"]
          description: Recent speed; null when unknown.
        eta_seconds:
          type: [number, "null"]
          description: Estimated seconds to finish; null when unknown.
        links:
          type: array
          description: self, results, series, spectrum, spec, and the plots spectrum-plot (/jobs/{jobId}/spectrum.svg) and series-plot (/jobs/{jobId}/series.svg?channel=x_top).
          items:
            $ref: "#/components/schemas/Link"

    JobList:
      type: object
      required: [jobs, links]
      properties:
        jobs:
          type: array
          items:
            $ref: "#/components/schemas/StatusInfo"
        links:
          type: array
          description: self, and next when there are more jobs.
          items:
            $ref: "#/components/schemas/Link"

    FieldError:
      type: object
      required: [path, value, allowed]
      properties:
        path:
          type: string
          description: The field path as the spec spells it, e.g. scene.walls[1].nx; empty for the whole document.
        value:
          type: string
          description: The value given, as JSON text.
        allowed:
          type: string
          description: What is allowed there.

    Problem:
      type: object
      description: |
        RFC 9457 problem details. `type` is https://sandpile.example/problems/ followed by
        one of: malformed-json (400), invalid-parameter (400), bad-request (400),
        unauthorized (401), not-found (404), method-not-allowed (405), job-not-ready (409),
        job-failed (409), job-dismissed (409), job-final (409, also for a finished sweep),
        body-not-allowed (400: a body on a request that takes none, refused unread and the
        connection closed), length-required (411), payload-too-large (413), uri-too-long (414),
        unsupported-media-type (415), range-not-satisfiable (416), misdirected-request (421),
        validation (422), sweep-validation (422), resource-cap (422),
        idempotency-key-reused (422), headers-too-large (431), internal (500),
        overloaded (503), queue-full (503, with Retry-After), insufficient-storage (507, with
        Retry-After).
      required: [type, title, status, detail]
      properties:
        type:
          type: string
          format: uri
        title:
          type: string
        status:
          type: integer
        detail:
          type: string
        errors:
          type: array
          description: For malformed-json and validation, every problem of the spec; for sweep-validation, every problem of the sweep request and its children (grid values at grid[i].values[j], the base spec's at base.<path>).
          items:
            $ref: "#/components/schemas/FieldError"
        parameter:
          type: string
          description: For invalid-parameter, the parameter.
        available:
          type: array
          description: For an unknown series channel, the channels there are.
          items:
            type: string
        job_status:
          $ref: "#/components/schemas/JobStatus"
        estimate:
          type: number
          description: For resource-cap of a job (or of one child of a sweep), the estimated particle-steps (settle + transient + run, sandpile/cost_model.h).
        cap:
          type: number
          description: For resource-cap of a job (or of one child of a sweep), the server's per-job cap on particle-steps (--max-particle-steps).
        particles:
          type: number
          description: For resource-cap, the estimated peak particles (initial pile + table + fed).
        steps:
          type: number
          description: For resource-cap, the steps, (scene.pile.settle_time + run.transient + run.duration) / run.dt.
        cost:
          type: object
          description: For resource-cap, the whole cost estimate (sandpile/cost_model.h CostEstimate, every member by its name, counts [1] and bytes).
          additionalProperties:
            type: number
        caps:
          type: object
          description: For resource-cap, the server's per-job caps (max_particles, max_particle_steps, max_memory_bytes, max_profile_values).
          additionalProperties:
            type: number
        queued:
          type: integer
          description: For queue-full, the accepted jobs not yet started.
        adding:
          type: integer
          description: For queue-full, the jobs this request would have added.
        max_queued_jobs:
          type: integer
          description: For queue-full, the server's bound (--max-queued-jobs).
        retry_after_seconds:
          type: integer
          description: For insufficient-storage, the Retry-After given [s].
        jobID:
          type: string
          description: For idempotency-key-reused, the job created with the key.
        sweep_estimate:
          $ref: "#/components/schemas/SweepEstimate"
          description: For resource-cap of a sweep over the CPU-hour cap, the sweep's whole estimate.
        cap_cpu_hours:
          type: number
          description: For resource-cap of a sweep over the CPU-hour cap, the server's cap (--max-sweep-cpu-hours) [CPU hours].
        sweepID:
          type: string
          description: For idempotency-key-reused on POST /sweeps, the sweep created with the key.
        sweep_status:
          $ref: "#/components/schemas/SweepState"
          description: For job-final on DELETE /sweeps/{sweepId}, the sweep's status.

    SweepState:
      type: string
      enum: [accepted, running, successful, failed, dismissed]
      description: |
        From the children's statuses: accepted while every child is accepted (an external
        sweep until it is exported), running while any child is not final; once every child
        is final, dismissed if the sweep was dismissed, else failed if any child failed, else
        dismissed if any child was dismissed, else successful.

    SweepEstimate:
      type: object
      description: |
        The sweep's cost, estimated from its child specs before anything is queued (the cost
        model, sandpile/cost_model.h; docs/sweeps.md "Cost"). Per child: the pile's steps
        (scene.pile.settle_time when scene.initial_pile, plus scene.pile.feed_max_time +
        settle_time for preparation "fed") x the lattice pile and table, counted once per
        distinct pile and not at all for a pile the server's pile cache holds already (local
        sweeps only: cached_piles), + the run's steps ((run.transient + run.duration) / run.dt)
        x the pile, table and fed particles present on average; cpu_seconds = particle_steps /
        rate; wall_seconds = max(cpu_seconds / workers, the longest child, whose pile counts
        unless cached). The per-job caps count every child's pile preparation, cached or not.
      required: [children, points, particle_steps, cpu_seconds, cpu_hours, wall_seconds, workers, rate, rate_source, formula, sleeping_children, freezing_children]
      properties:
        children:
          type: integer
          minimum: 1
          description: Child jobs, points x replicas.
        points:
          type: integer
          minimum: 1
          description: Grid points.
        piles:
          type: integer
          minimum: 0
          description: Distinct initial piles (pile fingerprints) among the children; a pile shared by several children (sweep pile_seeds "per_replica") is counted once.
        cached_piles:
          type: integer
          minimum: 0
          description: Of those piles, the ones whose file the server's pile cache (--pile-cache) holds already; their preparation is not counted (a file the cache then refuses is rebuilt, which the estimate leaves out). Always 0 for an external (SLURM) sweep, whose jobs have a pile cache of their own.
        particle_steps:
          type: number
          description: Estimated particles x time steps, summed over the children [particle-steps].
        cpu_seconds:
          type: number
          description: particle_steps / rate [s of one worker].
        cpu_hours:
          type: number
          description: cpu_seconds / 3600, what --max-sweep-cpu-hours caps [h].
        wall_seconds:
          type: number
          description: max(cpu_seconds / workers, the longest child) on this server's workers; each child runs whole on one worker [s].
        workers:
          type: integer
          minimum: 1
          description: This server's job workers.
        rate:
          type: number
          exclusiveMinimum: 0
          description: Particle-steps per second of one worker [1/s].
        rate_source:
          type: string
          description: >-
            Where rate comes from, "measured: median over the last N jobs this server ran" or
            "default: ..." (--sweep-rate, default 1e7, until the server has timed a job of its own).
        formula:
          type: string
          description: The estimate's formula, spelled out.
        sleeping_children:
          type: integer
          minimum: 0
          description: Children with scene.effects.sleeping, which the model costs as if awake.
        freezing_children:
          type: integer
          minimum: 0
          description: Children with scene.effects.freezing (3D), which the model costs as if nothing froze.
        upper_bound:
          type: string
          description: >-
            Present when some children sleep or freeze: the estimate counts their resting grains
            as awake, so it is an upper bound (sleeping measured 11 to 39 times the cost at T = 80,
            2.2 times at (160, 20, 5), docs/performance.md "Sleeping"; freezing 2.4 times at
            (30, 30, 2), docs/model.md).

    SweepStatus:
      type: object
      description: A sweep's status document.
      required: [sweepID, type, status, created, dismissed, finished, executor, children, points, replicas, counts, progress, eta_seconds, eta_basis, estimate, links]
      properties:
        sweepID:
          type: string
          pattern: "^[0-9a-f]{32}$"
        type:
          type: string
          enum: [sweep]
        status:
          $ref: "#/components/schemas/SweepState"
        created:
          type: string
          format: date-time
          description: RFC 3339, UTC.
        dismissed:
          type: [string, "null"]
          format: date-time
          description: RFC 3339, UTC, when the sweep was dismissed; null if it was not.
        finished:
          type: [string, "null"]
          format: date-time
          description: RFC 3339, UTC, when its last child became successful, failed or dismissed; null while a child is queued or running.
        executor:
          type: string
          enum: [local, external]
          description: local, this server's workers; external, a batch system (sandpile-sweep export / import, docs/sweeps.md).
        children:
          type: integer
          minimum: 1
          description: Child jobs, points x replicas.
        points:
          type: integer
          minimum: 1
          description: Grid points.
        replicas:
          type: integer
          minimum: 1
          maximum: 1000
          description: Child jobs per grid point.
        counts:
          type: object
          description: Child jobs by status.
          required: [accepted, running, successful, failed, dismissed]
          properties:
            accepted:
              type: integer
              minimum: 0
            running:
              type: integer
              minimum: 0
            successful:
              type: integer
              minimum: 0
            failed:
              type: integer
              minimum: 0
            dismissed:
              type: integer
              minimum: 0
        progress:
          type: integer
          minimum: 0
          maximum: 100
          description: Percent of the sweep done, each child weighted by its estimated cost (a final child counts whole), rounded down; 100 when every child is final.
        eta_seconds:
          type: [number, "null"]
          description: Estimated seconds to finish (server/sweeps/sweep_service.h sweepEta). A running child takes its own ETA; any other child left its estimated cost not yet done times the seconds per particle-step that this sweep's successful children took (eta_basis "children finished"), or, before any has finished, 1 / the server's rate (eta_basis "rate"), a child's cost holding its initial pile's preparation only where it built the pile or will build it (once per pile the pile cache lacks); the running children hold a worker each and the queued ones go to the worker free first. Workers busy with other jobs are not counted. 0 when every child is final; null for an external sweep still running [s].
        eta_basis:
          type: [string, "null"]
          enum: ["children finished", "rate", null]
          description: What eta_seconds rests on; null when every child is final or the sweep is external.
        estimate:
          $ref: "#/components/schemas/SweepEstimate"
        children_dismissed:
          type: integer
          minimum: 0
          description: Only in the answer to DELETE, the children it dismissed.
        links:
          type: array
          description: self, results (JSON and CSV), alpha, alpha-vs-ratio (SVG, alpha against the paper's T / T*) and jobs (GET /jobs?sweep=).
          items:
            $ref: "#/components/schemas/Link"

    SweepDryRun:
      type: object
      description: The answer to POST /sweeps?dry_run=true; nothing was stored.
      required: [dry_run, estimate, points, children, request]
      properties:
        dry_run:
          type: boolean
          enum: [true]
        estimate:
          $ref: "#/components/schemas/SweepEstimate"
        points:
          type: array
          description: The grid points in order (last axis fastest), each as {field path -> value}.
          items:
            type: object
            additionalProperties: true
        children:
          type: integer
          minimum: 1
          description: Child jobs, points x replicas.
        request:
          $ref: "./sweep.schema.json"
          description: The request as it would be stored, in canonical form (the base spec with every field, replicas and executor given).

    SweepList:
      type: object
      required: [sweeps, links]
      properties:
        sweeps:
          type: array
          items:
            $ref: "#/components/schemas/SweepStatus"
        links:
          type: array
          description: self, and next when there are more sweeps.
          items:
            $ref: "#/components/schemas/Link"

    SweepFit:
      type: [object, "null"]
      description: A power-law fit S(f) ~ f^alpha of a pooled spectrum over its fit range; null when no replica has the spectrum.
      required: [value, stderr, stderr_method, segments, points, fit_range]
      properties:
        value:
          type: [number, "null"]
          description: The exponent [1].
        stderr:
          type: [number, "null"]
          description: Its standard error [1].
        stderr_method:
          type: string
          description: segment_spread, from the spread of the fits of every segment of every replica; regression, the regression's own standard error.
        segments:
          type: integer
          minimum: 0
          description: Spectrum segments averaged, over all replicas.
        points:
          type: integer
          minimum: 0
          description: Frequencies in the fit range.
        fit_range:
          type: array
          description: "[f_lo, f_hi] [sqrt(g/d)]"
          minItems: 2
          maxItems: 2
          items:
            type: [number, "null"]

    SweepRow:
      type: object
      description: One grid point, its successful replicas pooled.
      required: [point, parameters, replicas, replicas_successful, replicas_failed, replicas_dismissed, complete, jobs, alpha, alpha_K, alpha_phi, alpha_theta, T_a, f_w, T_s, Ts_over_Ta, T_star, T_star_reference, T_over_T_star, messages]
      properties:
        point:
          type: integer
          minimum: 0
          description: The point's index in the grid (last axis fastest).
        parameters:
          type: object
          description: The point's values, {field path -> value}.
          additionalProperties: true
        replicas:
          type: integer
          minimum: 1
        replicas_successful:
          type: integer
          minimum: 0
        replicas_failed:
          type: integer
          minimum: 0
        replicas_dismissed:
          type: integer
          minimum: 0
        complete:
          type: boolean
          description: True when every replica of the point succeeded.
        jobs:
          type: array
          description: The ids of the successful replicas pooled.
          items:
            type: string
            pattern: "^[0-9a-f]{32}$"
        alpha:
          $ref: "#/components/schemas/SweepFit"
          description: The fit of the pooled spectrum of x_top.
        alpha_K:
          $ref: "#/components/schemas/SweepFit"
          description: The fit of the pooled spectrum of the kinetic energy K.
        alpha_phi:
          $ref: "#/components/schemas/SweepFit"
          description: 3D scenes (scene.dimension 3) only, else null; the fit of the pooled spectrum of the top's azimuth phi (alpha is null in 3D, and the alpha plots draw alpha_phi).
        alpha_theta:
          $ref: "#/components/schemas/SweepFit"
          description: 3D scenes only, else null; the fit of the pooled spectrum of the avalanche direction theta.
        T_a:
          type: [object, "null"]
          description: The avalanche lifetime, the runs of every replica pooled (paper definition); null when not known.
          required: [value, stderr, runs, censored]
          properties:
            value:
              type: [number, "null"]
              description: Mean run duration [sqrt(d/g)].
            stderr:
              type: [number, "null"]
              description: Its standard error [sqrt(d/g)].
            runs:
              type: integer
              minimum: 0
              description: Runs averaged.
            censored:
              type: integer
              minimum: 0
              description: Runs cut by a series end, left out.
        f_w:
          type: [object, "null"]
          description: The avalanche size f(w), averaged over replicas; null when not known.
          required: [value, stderr, replicas]
          properties:
            value:
              type: [number, "null"]
              description: Mean over replicas [particles].
            stderr:
              type: [number, "null"]
              description: Standard error across replicas, null with fewer than two [particles].
            replicas:
              type: integer
              minimum: 0
              description: Replicas with a value.
        T_s:
          type: [number, "null"]
          description: T f(w), T the feed interval, with the point's own f(w) [sqrt(d/g)].
        Ts_over_Ta:
          type: [number, "null"]
          description: T_s / T_a with the point's own T_a and f(w) (not the paper's T / T*, which is T_over_T_star) [1].
        T_star:
          type: [number, "null"]
          description: T_a / f(w) of the point's own T_a and f(w) (the paper's T* only at the reference interval; see T_star_reference) [sqrt(d/g)].
        T_star_reference:
          type: [number, "null"]
          description: The paper's T* = T_a / f(w) of the point with the same values of the other axes at the sweep's t_star_reference_interval (80 by default); null when there is no such point or it has no T_a or f(w) yet (messages says which) [sqrt(d/g)].
        T_over_T_star:
          type: [number, "null"]
          description: T / T_star_reference, the x axis of the paper's Fig. aTaTs [1].
        messages:
          type: array
          description: 'Parts that could not be pooled, "part: why".'
          items:
            type: string

    SweepResults:
      type: object
      description: The sweep's results table; available while it runs (partial rows).
      required: [sweepID, complete, axes, rows, t_star_reference_interval, t_star_references]
      properties:
        sweepID:
          type: string
          pattern: "^[0-9a-f]{32}$"
        complete:
          type: boolean
          description: True when every point is complete.
        axes:
          type: array
          description: The grid's field paths, in order.
          items:
            type: string
        rows:
          type: array
          description: One per grid point, in point order.
          items:
            $ref: "#/components/schemas/SweepRow"
        t_star_reference_interval:
          type: number
          description: The feed interval whose points give T* (the request's, 80 by default) [sqrt(d/g)].
        t_star_references:
          type: array
          description: One per combination of the axes other than scene.feed.interval (each table width), in the order of the rows.
          items:
            type: object
            required: [parameters, point, feed_interval, T_a, f_w, T_star, message]
            properties:
              parameters:
                type: object
                description: The values of the other axes, {field path -> value}.
                additionalProperties: true
              point:
                type: [integer, "null"]
                description: The grid point at the reference interval, null when the grid has none.
              feed_interval:
                type: number
                description: The reference interval [sqrt(d/g)].
              T_a:
                type: [number, "null"]
                description: The reference point's pooled T_a [sqrt(d/g)].
              f_w:
                type: [number, "null"]
                description: The reference point's f(w) [particles].
              T_star:
                type: [number, "null"]
                description: T_a / f_w [sqrt(d/g)].
              message:
                type: [string, "null"]
                description: Why there is no T*, or a note; null otherwise.

    Health:
      type: object
      required: [status]
      properties:
        status:
          type: string
          enum: [ok, degraded]
        storage:
          type: array
          description: Only when degraded, one entry per place whose writes fail.
          items:
            type: object
            required: [place, reason, since, seconds, failed_writes]
            properties:
              place:
                type: string
                enum: [store, pile_cache]
                description: store (the SQLite file, its write-ahead log and the jobs' checkpoints in it) or pile_cache (--pile-cache).
              reason:
                type: string
                description: The first failed write's error, e.g. "database or disk is full", "Read-only file system".
              since:
                type: string
                format: date-time
              seconds:
                type: number
                description: How long the episode has lasted [s].
              failed_writes:
                type: integer
                description: Writes that failed in this episode (retries included).

    Results:
      type: object
      description: |
        results.json of the job: among others `alpha` and `alpha_K` (power-law exponents of
        the spectra with their fits), `T_a`, `T_a_deflickered`, `f_w`, `T_s`, `T_star`,
        `modes`, `analysis_messages` (docs/analysis.md), and `state_hash`, the hash of the
        final engine state and series (the same spec and seed give the same hash). `alpha_K`,
        `T_a`, `T_a_deflickered` and `modes` come from k_l and k_r, which count the particles
        over the table by default (`observables.k_lr_counts` "table"; "pile" only those in
        contact; "all" for every mobile
        particle, as jobs stored before "table" became the default do): docs/model.md "What k_l and k_r count".
        `mode_memory` holds the mode-memory experiment of `scene.feed.pauses` (Tables SM1 and
        SM2 with counts, fractions and binomial standard errors, and the list of cycles; null
        without pauses): docs/analysis.md "Mode memory", and as CSV at
        `/jobs/{jobId}/mode-memory` and `/jobs/{jobId}/mode-memory-cycles`.
      additionalProperties: true

    SeriesDocument:
      type: object
      required: [columns, rows, data]
      properties:
        columns:
          type: array
          items:
            type: object
            required: [name, unit]
            properties:
              name:
                type: string
              unit:
                type: string
        rows:
          type: integer
          minimum: 0
        data:
          type: object
          description: One array per channel, keyed by its name; a non-finite value is null.
          additionalProperties:
            type: array
            items:
              type: [number, "null"]
