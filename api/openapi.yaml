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

    Every error is an RFC 9457 problem document (`application/problem+json`); see the
    `Problem` schema for the problem types.

    Authentication: when the server is started with `--token T`, every route but `/health`
    needs `Authorization: Bearer T` (401 with `WWW-Authenticate: Bearer` otherwise); without
    `--token` no route needs it.
servers:
  - url: http://127.0.0.1:8080
    description: a local server (sandpile-server --port 8080)
tags:
  - name: jobs
    description: Submit, list, inspect and dismiss jobs.
  - name: outputs
    description: What a successful job produced.
  - name: service
    description: Health and metrics of the server.
security:
  - bearerAuth: []

paths:
  /health:
    get:
      tags: [service]
      operationId: getHealth
      summary: Liveness check
      description: Always open, also when the server has a token.
      security: []
      responses:
        "200":
          description: The server is serving.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Health"
        "405":
          $ref: "#/components/responses/MethodNotAllowed"
        "500":
          $ref: "#/components/responses/Internal"

  /metrics:
    get:
      tags: [service]
      operationId: getMetrics
      summary: Prometheus metrics
      description: |
        Prometheus text exposition format 0.0.4: `sandpile_jobs{status="..."}` (gauge, one
        line per status), `sandpile_simulated_steps_total` (counter, time steps simulated by
        this server process) and `sandpile_busy_workers` (gauge), each with `# HELP` and
        `# TYPE` lines.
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
        "401":
          $ref: "#/components/responses/Unauthorized"
        "500":
          $ref: "#/components/responses/Internal"

  /jobs:
    post:
      tags: [jobs]
      operationId: createJob
      summary: Submit a job
      description: |
        The body is a job spec; every field is optional and takes the default of the schema.
        The spec is validated in full (every error reported with its field path) and checked
        against the resource cap: the estimated particles x steps must not exceed the
        server's `--max-particle-steps` (default 2e12), where particles ~ w^2/6 + w for the
        table width w (`scene.table_width`) and steps = (`run.transient` + `run.duration`) /
        `run.dt`. The job is stored in its canonical form (every field present).

        Order of the checks: token (401), a body length at all (411), body size (413, also
        for chunked uploads), content type (415), Idempotency-Key (400), JSON syntax (400),
        spec (422), resource cap (422).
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
            out-of-range values; every one in `errors`), exceeds the resource cap
            (`resource-cap`: `estimate`, `cap`, `particles` and `steps` given), or the
            Idempotency-Key was used before for another spec (`idempotency-key-reused`).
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
                        allowed: (0, 0.1]
                resourceCap:
                  summary: A job over the resource cap
                  value:
                    type: https://sandpile.example/problems/resource-cap
                    title: Job exceeds the resource cap
                    status: 422
                    detail: "estimated particles x steps 6686666666666666 exceeds the cap 2e+12 (particles ~ w^2/6 + w = 668666.6666666666 for table width w = 2000; steps = (run.transient + run.duration) / run.dt = 1e+10)"
                    estimate: 6.686666666666666e+15
                    cap: 2.0e+12
                    particles: 668666.6666666666
                    steps: 1.0e+10
        "500":
          $ref: "#/components/responses/Internal"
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
        "500":
          $ref: "#/components/responses/Internal"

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
        "500":
          $ref: "#/components/responses/Internal"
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
        "500":
          $ref: "#/components/responses/Internal"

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
        "500":
          $ref: "#/components/responses/Internal"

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
          description: Comma-separated channel names, in the order wanted; all channels when absent.
          schema:
            type: string
          example: t,x_top
        - $ref: "#/components/parameters/Format"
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
        "500":
          $ref: "#/components/responses/Internal"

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
        "500":
          $ref: "#/components/responses/Internal"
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
        "500":
          $ref: "#/components/responses/Internal"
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
        "500":
          $ref: "#/components/responses/Internal"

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
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      description: A second POST with the same key and spec returns the job of the first (200) instead of creating one.
      schema:
        type: string
        minLength: 1
        maxLength: 255

  headers:
    Location:
      description: The new job's status document, /jobs/{jobId}.
      schema:
        type: string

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
          description: self, results, series and spectrum.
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
        job-failed (409), job-dismissed (409), job-final (409), length-required (411),
        payload-too-large (413), uri-too-long (414), unsupported-media-type (415),
        validation (422), resource-cap (422), idempotency-key-reused (422), internal (500).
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
          description: For malformed-json and validation, every problem of the spec.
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
          description: For resource-cap, the estimated particles x steps.
        cap:
          type: number
          description: For resource-cap, the server's cap.
        particles:
          type: number
          description: For resource-cap, the estimated particles, w^2/6 + w.
        steps:
          type: number
          description: For resource-cap, the steps, (run.transient + run.duration) / run.dt.
        jobID:
          type: string
          description: For idempotency-key-reused, the job created with the key.

    Health:
      type: object
      required: [status]
      properties:
        status:
          type: string
          enum: [ok]

    Results:
      type: object
      description: |
        results.json of the job: among others `alpha` and `alpha_K` (power-law exponents of
        the spectra with their fits), `T_a`, `T_a_deflickered`, `f_w`, `T_s`, `T_star`,
        `modes`, `analysis_messages` (docs/analysis.md), and `state_hash`, the hash of the
        final engine state (the same spec and seed give the same hash).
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
