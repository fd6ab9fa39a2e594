// A flight-sim host written against RTI Connext (npm's rticonnextdds-connector, XML App
// Creation: rti_host.xml) that drives the Cyclone DDS platform services over loopback DDS:
//
//   1. waits until it reads PlatformState for its platform and its ModeRequest writer has
//      matched --request-readers (1) readers (the plant, and a recorder that is to hold the
//      requests: they are volatile, so a reader matched after the ENGAGE never sees it);
//   2. sends ModeRequest ENGAGE (repeated every 250 ms until the state's mode shows it taken:
//      mode requests are volatile, and the plant refuses an ENGAGE until the controller and
//      the cueing have answered `engage_answers` states in a row, docs/service.md);
//   3. publishes PoseDemand at --rate Hz (50) from the first ENGAGE on: a 1 Hz heave sine,
//      z = 0.55 + 0.05 sin(2π t) (t from the first demand), the other axes 0, with its exact
//      rates (has_rates);
//   4. --demand-seconds (8) after the ENGAGE was taken, and after at least --min-engaged s
//      (4.5) in ENGAGED, sends PARK (repeated until the mode shows it), stops the demands and
//      waits for IDLE;
//   5. takes PlatformState throughout (every sample counted; every --decode-every'th (4) and
//      the newest of each take decoded, so that decoding 1 kHz of states costs the services'
//      shared CPUs little) and prints one JSON line: states read, modes in order, the heave
//      range while ENGAGED, and the amplitude and phase lag of the platform's z against its
//      demand (least-squares fit of c + a sin(2πt) + b cos(2πt) over the decoded ENGAGED states
//      from --settle s (1) after ENGAGED was first seen until the PARK).
// Once its participant exists it writes "rti_host: participant up" to stderr.
//
// Exits 0 when all of that happened; otherwise prints the JSON line with "ok": false and an
// "error", the message on stderr, and exits 1. Every wait is bounded, and --timeout (60 s)
// bounds the whole run (exit 3).
//
// Usage: node rti_host.js --domain N [--platform-id N] [--xml FILE] [--connector DIR]
//          [--rate HZ] [--demand-seconds S] [--min-engaged S] [--settle S] [--decode-every N]
//          [--wait-state S] [--request-readers N] [--engage-timeout S] [--park-timeout S] [--timeout S]
// --connector: the rticonnextdds-connector package directory (default: require's search path,
// e.g. NODE_PATH).
'use strict'

const path = require('node:path')
const { performance } = require('node:perf_hooks')

const MODES = ['POWER_UP', 'IDLE', 'ENGAGING', 'ENGAGED', 'PARKING', 'FAULT', 'ESTOP']
const MODE = Object.fromEntries(MODES.map((m, i) => [m, i]))
const HEAVE_CENTRE = 0.55 // m, the neutral height (deploy/config/paper.toml nominal_height)
const HEAVE_AMPLITUDE = 0.05 // m
const HEAVE_FREQUENCY = 1.0 // Hz
const W = 2 * Math.PI * HEAVE_FREQUENCY
const REQUEST_REPEAT_MS = 250

function parseArgs (argv) {
  const o = {
    domain: null,
    platformId: 0,
    xml: path.join(__dirname, 'rti_host.xml'),
    connector: 'rticonnextdds-connector',
    rate: 50,
    demandSeconds: 8,
    minEngaged: 4.5,
    settle: 1.0,
    decodeEvery: 4,
    waitState: 20,
    requestReaders: 1,
    engageTimeout: 12,
    parkTimeout: 12,
    timeout: 60
  }
  const numeric = {
    '--domain': 'domain',
    '--platform-id': 'platformId',
    '--rate': 'rate',
    '--demand-seconds': 'demandSeconds',
    '--min-engaged': 'minEngaged',
    '--settle': 'settle',
    '--decode-every': 'decodeEvery',
    '--wait-state': 'waitState',
    '--request-readers': 'requestReaders',
    '--engage-timeout': 'engageTimeout',
    '--park-timeout': 'parkTimeout',
    '--timeout': 'timeout'
  }
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i]
    const v = argv[i + 1]
    if (a === '--help' || a === '-h') {
      process.stdout.write('usage: node rti_host.js --domain N [--platform-id N] [--xml FILE] ' +
        '[--connector DIR] [--rate HZ] [--demand-seconds S] [--min-engaged S] [--settle S] ' +
        '[--decode-every N] ' +
        '[--wait-state S] [--request-readers N] [--engage-timeout S] [--park-timeout S] [--timeout S]\n')
      process.exit(0)
    }
    if (v === undefined) usage(`${a} needs a value`)
    if (a in numeric) {
      const n = Number(v)
      if (!Number.isFinite(n) || n < 0) usage(`${a} ${v}: not a non-negative number`)
      o[numeric[a]] = n
    } else if (a === '--xml') {
      o.xml = path.resolve(v)
    } else if (a === '--connector') {
      o.connector = path.resolve(v)
    } else {
      usage(`unknown option ${a}`)
    }
    i++
  }
  if (o.domain === null || !Number.isInteger(o.domain) || o.domain > 232) {
    usage('--domain N (0..232) is required')
  }
  if (!Number.isInteger(o.platformId)) usage('--platform-id must be an integer')
  if (o.rate <= 0 || o.rate > 1000) usage('--rate must be in (0, 1000] Hz')
  if (!Number.isInteger(o.decodeEvery) || o.decodeEvery < 1) {
    usage('--decode-every must be a positive integer')
  }
  return o
}

function usage (msg) {
  process.stderr.write(`rti_host: ${msg}\n`)
  process.exit(2)
}

// Least squares z ≈ c + a sin(ωt) + b cos(ωt): amplitude hypot(a, b), z ≈ c + A sin(ωt + φ)
// with φ = atan2(b, a), i.e. z lags the demand sin(ωt) by −φ/ω seconds (wrapped to half a
// period either way).
function fitSine (ts, zs, w) {
  const n = ts.length
  // Normal equations of the basis [1, sin, cos].
  const m = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
  const r = [0, 0, 0]
  for (let k = 0; k < n; k++) {
    const f = [1, Math.sin(w * ts[k]), Math.cos(w * ts[k])]
    for (let i = 0; i < 3; i++) {
      r[i] += f[i] * zs[k]
      for (let j = 0; j < 3; j++) m[i][j] += f[i] * f[j]
    }
  }
  const x = solve3(m, r)
  if (x === null) return null
  const [c, a, b] = x
  let ss = 0
  for (let k = 0; k < n; k++) {
    const e = zs[k] - (c + a * Math.sin(w * ts[k]) + b * Math.cos(w * ts[k]))
    ss += e * e
  }
  const period = 2 * Math.PI / w
  let lag = -Math.atan2(b, a) / w
  while (lag <= -period / 2) lag += period
  while (lag > period / 2) lag -= period
  return { offset: c, amplitude: Math.hypot(a, b), lag_s: lag, rms_residual: Math.sqrt(ss / n) }
}

// Gaussian elimination with partial pivoting; null when singular.
function solve3 (m, r) {
  const a = m.map((row, i) => [...row, r[i]])
  for (let c = 0; c < 3; c++) {
    let p = c
    for (let i = c + 1; i < 3; i++) if (Math.abs(a[i][c]) > Math.abs(a[p][c])) p = i
    if (Math.abs(a[p][c]) < 1e-12) return null
    ;[a[c], a[p]] = [a[p], a[c]]
    for (let i = 0; i < 3; i++) {
      if (i === c) continue
      const f = a[i][c] / a[c][c]
      for (let j = c; j < 4; j++) a[i][j] -= f * a[c][j]
    }
  }
  return [a[0][3] / a[0][0], a[1][3] / a[1][1], a[2][3] / a[2][2]]
}

const round = (x, digits = 6) => (Number.isFinite(x) ? Number(x.toPrecision(digits)) : x)

async function main () {
  const opt = parseArgs(process.argv.slice(2))
  // rti_host.xml takes the domain and the partition from these ($(NAME) in RTI XML).
  process.env.STEWART_RTI_DOMAIN = String(opt.domain)
  process.env.STEWART_RTI_PLATFORM_ID = String(opt.platformId)

  let rti
  try {
    rti = require(opt.connector)
  } catch (e) {
    process.stderr.write(`rti_host: cannot load rticonnextdds-connector (${opt.connector}): ` +
      `${e.message}\n`)
    process.exit(4)
  }

  const started = performance.now()
  // Wall clock (CLOCK_REALTIME, ms since the epoch) at a performance.now() reading: the
  // services stamp in CLOCK_REALTIME, the host schedules on the monotonic clock.
  const wallMs = (perfMs) => performance.timeOrigin + perfMs
  const wallNsString = (perfMs) =>
    (BigInt(Math.floor(wallMs(perfMs))) * 1000000n +
      BigInt(Math.round((wallMs(perfMs) % 1) * 1e6))).toString()

  // What the host saw.
  const seen = {
    states: 0,
    decoded: 0,
    otherPlatformStates: 0,
    modes: [],
    faultBits: 0,
    firstSeq: null,
    lastSeq: null,
    firstEngagedTau: null,
    // (tau, z) of every ENGAGED state, tau in s since the first demand (host clock).
    engagedT: [],
    engagedZ: [],
    demands: 0,
    requests: { engage: 0, park: 0 },
    firstStateS: null,
    engageTakenS: null,
    parkSentTau: null,
    idleAfterParkS: null
  }
  let mode = null
  let t0 = null // performance.now() of the first demand

  const connector = new rti.Connector('StewartRtiHost::Host', opt.xml)
  const demandOut = connector.getOutput('Publisher::PoseDemand')
  const requestOut = connector.getOutput('Publisher::ModeRequest')
  const stateIn = connector.getInput('Subscriber::PlatformState')
  process.stderr.write('rti_host: participant up\n')

  let closing = false
  const finish = async (error, code) => {
    if (closing) return
    closing = true
    const fit = t0 === null ? null : fitWindow()
    const out = {
      ok: !error,
      ...(error ? { error } : {}),
      platform_id: opt.platformId,
      domain: opt.domain,
      states: seen.states,
      modes: seen.modes,
      heave_min: fit && fit.zMin !== null ? round(fit.zMin) : null,
      heave_max: fit && fit.zMax !== null ? round(fit.zMax) : null,
      amplitude: fit && fit.fit ? round(fit.fit.amplitude) : null,
      lag_s: fit && fit.fit ? round(fit.fit.lag_s) : null,
      fit: fit
        ? {
            offset: fit.fit ? round(fit.fit.offset) : null,
            rms_residual: fit.fit ? round(fit.fit.rms_residual, 3) : null,
            window_s: [round(fit.from, 4), round(fit.to, 4)],
            samples: fit.n
          }
        : null,
      demand: { amplitude: HEAVE_AMPLITUDE, centre: HEAVE_CENTRE, frequency_hz: HEAVE_FREQUENCY },
      demands_sent: seen.demands,
      max_demand_gap_s: seen.maxDemandGap || 0,
      requests_sent: seen.requests,
      fault_bits_seen: seen.faultBits,
      states_decoded: seen.decoded,
      // States the plant published between the first and the last one read that this reader
      // never got (reliable, keep-last 200: only a host stalled for 200 ms loses any).
      states_missed: seen.firstSeq === null ? null : seen.lastSeq - seen.firstSeq + 1 - seen.states,
      other_platform_states: seen.otherPlatformStates,
      first_state_s: seen.firstStateS === null ? null : round(seen.firstStateS, 4),
      engage_taken_s: seen.engageTakenS === null ? null : round(seen.engageTakenS, 4),
      elapsed_s: round((performance.now() - started) / 1000, 4),
      host_cpu_s: round((process.cpuUsage().user + process.cpuUsage().system) / 1e6, 3)
    }
    process.stdout.write(JSON.stringify(out) + '\n')
    if (error) process.stderr.write(`rti_host: ${error}\n`)
    // Deleting the participant announces it gone to the Cyclone peers; bounded.
    const forced = setTimeout(() => process.exit(code), 5000)
    forced.unref()
    try {
      await connector.close(4)
    } catch (e) {
      process.stderr.write(`rti_host: closing the connector: ${e && e.message}\n`)
    }
    process.exit(code)
  }
  const fail = (msg) => finish(msg, 1)

  // The whole run is bounded.
  const watchdog = setTimeout(() => finish(`timed out after ${opt.timeout} s`, 3), opt.timeout * 1000)
  watchdog.unref()

  function fitWindow () {
    if (seen.firstEngagedTau === null) return { from: null, to: null, n: 0, fit: null }
    const from = seen.firstEngagedTau + opt.settle
    const to = seen.parkSentTau === null ? Infinity : seen.parkSentTau
    const ts = []
    const zs = []
    for (let k = 0; k < seen.engagedT.length; k++) {
      const t = seen.engagedT[k]
      if (t >= from && t <= to) {
        ts.push(t)
        zs.push(seen.engagedZ[k])
      }
    }
    const last = ts.length ? ts[ts.length - 1] : from
    // The heave's range over the same steady window as the fit (the engagement transient out).
    const zMin = zs.length ? Math.min(...zs) : null
    const zMax = zs.length ? Math.max(...zs) : null
    return { from, to: last, n: ts.length, zMin, zMax, fit: ts.length >= 10 ? fitSine(ts, zs, W) : null }
  }

  function demandZ (tau) {
    return [
      HEAVE_CENTRE + HEAVE_AMPLITUDE * Math.sin(W * tau),
      HEAVE_AMPLITUDE * W * Math.cos(W * tau),
      -HEAVE_AMPLITUDE * W * W * Math.sin(W * tau)
    ]
  }

  function sendDemand (now) {
    const tau = (now - t0) / 1000
    const [z, zDot, zDdot] = demandZ(tau)
    const inst = demandOut.instance
    inst.setFromJson({
      platform_id: opt.platformId,
      seq: seen.demands,
      pose: [0, 0, z, 0, 0, 0],
      has_rates: true,
      pose_dot: [0, 0, zDot, 0, 0, 0],
      pose_ddot: [0, 0, zDdot, 0, 0, 0],
      platform_time: 0 // used by lockstep hosts only (idl/stewart.idl)
    })
    // An int64 beyond 2^53 goes in as a string (the Connector refuses it as a number).
    inst.set('stamp_ns', wallNsString(now))
    demandOut.write()
    // The host's own longest silence between two demands (its scheduling, not the platform's).
    if (seen.lastDemandAt !== undefined) seen.maxDemandGap = Math.max(seen.maxDemandGap || 0, (now - seen.lastDemandAt) / 1000)
    seen.lastDemandAt = now
    seen.demands++
  }

  let requestSeq = 0
  function sendRequest (kind, now) {
    const inst = requestOut.instance
    inst.setFromJson({ platform_id: opt.platformId, seq: requestSeq++, request: kind })
    inst.set('stamp_ns', wallNsString(now))
    requestOut.write()
    seen.requests[kind === 'REQUEST_ENGAGE' ? 'engage' : 'park']++
  }

  function takeStates (now) {
    stateIn.take()
    const n = stateIn.samples.length
    for (let i = 0; i < n; i++) {
      if (!stateIn.infos.isValid(i)) continue // a dispose or unregister: no data
      // Counted, but decoded only every decodeEvery'th and the newest (the mode and the
      // fault bits of the newest are what the host acts on).
      if (i % opt.decodeEvery !== 0 && i !== n - 1) {
        seen.states++
        continue
      }
      const j = stateIn.samples.getJson(i)
      if (j.platform_id !== opt.platformId) {
        seen.otherPlatformStates++
        continue
      }
      seen.states++
      seen.decoded++
      if (seen.firstStateS === null) seen.firstStateS = (now - started) / 1000
      if (seen.firstSeq === null) seen.firstSeq = j.seq
      seen.lastSeq = j.seq
      seen.faultBits |= j.fault_bits
      const m = typeof j.mode === 'number' ? j.mode : MODE[String(j.mode).replace(/^MODE_/, '')]
      if (m !== mode) {
        mode = m
        seen.modes.push(MODES[m] || `MODE_${m}`)
      }
      if (m === MODE.ENGAGED && t0 !== null) {
        // The state's own stamp (the plant's CLOCK_REALTIME at publication) on the host's
        // demand clock.
        const tau = (Number(j.stamp_ns) / 1e6 - wallMs(t0)) / 1000
        const z = j.pose[2]
        if (seen.firstEngagedTau === null) seen.firstEngagedTau = tau
        if (seen.parkSentTau === null) {
          seen.engagedT.push(tau)
          seen.engagedZ.push(z)
        }
      }
    }
    stateIn.returnSamples()
  }

  // The host's loop: one tick per demand period, on absolute times (no drift).
  const periodMs = 1000 / opt.rate
  let phase = 'wait_state'
  let phaseSince = performance.now()
  let lastRequestMs = -Infinity
  let engageTaken = null // performance.now() when the state first showed the ENGAGE taken
  let tick = 0
  const enter = (p, now) => {
    phase = p
    phaseSince = now
    lastRequestMs = -Infinity
  }

  const step = () => {
    if (closing) return
    const now = performance.now()
    try {
      takeStates(now)
      if (mode === MODE.FAULT || mode === MODE.ESTOP || seen.faultBits !== 0) {
        return fail(`platform in ${MODES[mode]} (fault bits 0x${seen.faultBits.toString(16)}) ` +
          `during ${phase}`)
      }
      const inPhase = (now - phaseSince) / 1000
      switch (phase) {
        case 'wait_state':
          if (seen.states > 0 && requestOut.matchedSubscriptions.length >= opt.requestReaders) {
            t0 = now
            enter('engage', now)
          } else if (inPhase > opt.waitState) {
            const pubs = stateIn.matchedPublications.length
            const subs = demandOut.matchedSubscriptions.length
            const reqs = requestOut.matchedSubscriptions.length
            return fail(`no PlatformState for platform ${opt.platformId}, or fewer than ` +
              `${opt.requestReaders} request readers, within ${opt.waitState} s (${seen.states} ` +
              `states; matched: ${pubs} state writers, ${subs} demand readers, ${reqs} request ` +
              'readers)')
          }
          break
        case 'engage':
          if (mode === MODE.ENGAGING || mode === MODE.ENGAGED) {
            seen.engageTakenS = (now - started) / 1000
            engageTaken = now
            enter('run', now)
          } else if (inPhase > opt.engageTimeout) {
            return fail(`ENGAGE not taken within ${opt.engageTimeout} s (mode ${MODES[mode]}, ` +
              `${seen.requests.engage} requests; matched request readers: ` +
              `${requestOut.matchedSubscriptions.length})`)
          } else if (now - lastRequestMs >= REQUEST_REPEAT_MS) {
            sendRequest('REQUEST_ENGAGE', now)
            lastRequestMs = now
          }
          break
        case 'run': {
          const engagedFor = seen.firstEngagedTau === null
            ? 0
            : (now - t0) / 1000 - seen.firstEngagedTau
          const sinceEngage = (now - engageTaken) / 1000
          if (sinceEngage >= opt.demandSeconds && engagedFor >= opt.minEngaged) {
            seen.parkSentTau = (now - t0) / 1000
            enter('park', now)
          } else if (sinceEngage > opt.demandSeconds + opt.engageTimeout) {
            return fail(`only ${engagedFor.toFixed(2)} s in ENGAGED ` +
              `${sinceEngage.toFixed(1)} s after the ENGAGE was taken (mode ${MODES[mode]})`)
          } else if (mode !== MODE.ENGAGING && mode !== MODE.ENGAGED) {
            return fail(`left ENGAGING/ENGAGED for ${MODES[mode]} before the PARK`)
          }
          break
        }
        case 'park':
          if (mode === MODE.PARKING || mode === MODE.IDLE) {
            enter('wait_idle', now)
          } else if (inPhase > opt.parkTimeout) {
            return fail(`PARK not taken within ${opt.parkTimeout} s (mode ${MODES[mode]})`)
          } else if (now - lastRequestMs >= REQUEST_REPEAT_MS) {
            sendRequest('REQUEST_PARK', now)
            lastRequestMs = now
          }
          break
        case 'wait_idle':
          if (mode === MODE.IDLE) {
            seen.idleAfterParkS = (now - started) / 1000
            const w = fitWindow()
            if (!w.fit) {
              return fail(`too few ENGAGED states to fit (${w.n} in the steady window)`)
            }
            if (w.to - w.from < 2 / HEAVE_FREQUENCY) {
              return fail(`steady ENGAGED window only ${(w.to - w.from).toFixed(2)} s ` +
                '(2 periods needed)')
            }
            return finish(null, 0)
          } else if (inPhase > opt.parkTimeout) {
            return fail(`not back in IDLE ${opt.parkTimeout} s after the PARK was taken ` +
              `(mode ${MODES[mode]})`)
          }
          break
      }
      if (phase === 'engage' || phase === 'run') sendDemand(now)
    } catch (e) {
      return fail(`${e && e.name}: ${e && e.message ? e.message.trim() : e}`)
    }
    // The next period on the absolute grid; periods the event loop overran are skipped, not
    // caught up in a burst.
    tick = Math.max(tick + 1, Math.ceil((performance.now() - started) / periodMs))
    setTimeout(step, Math.max(0, started + tick * periodMs - performance.now()))
  }
  step()
}

main().catch((e) => {
  process.stderr.write(`rti_host: ${e && e.stack ? e.stack : e}\n`)
  process.exit(1)
})
