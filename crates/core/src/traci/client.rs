//! The TraCI client: connecting (with fast retries) or launching SUMO, the version handshake,
//! and commands sent alone or batched, several in one message with one round trip.
//! Subscription results arrive decoded with every simulationStep reply.
//!
//! A simulationStep always travels in a message of its own. SUMO (measured on 1.28) answers a
//! message that holds a step with the step's reply alone: the replies of the commands batched
//! with it are dropped, so a batch cannot carry a step.

use std::net::SocketAddr;
use std::ops::Range;
use std::path::Path;
use std::time::{Duration, Instant};

use bytes::{Bytes, BytesMut};
use tokio::net::TcpStream;

use super::codec::{self, Reader, Status, SubscriptionResult};
use super::connection::Connection;
use super::constants::*;
use super::domain::{Command, Decoder, Expect, Get, Set, Subscription, control};
use super::error::{CommandError, Error, FatalError};
use crate::sumo::SumoArgs;
use crate::sumo::listener::{Holder, holder_of};
use crate::sumo::process::{ProcessError, SumoProcess, free_port};

/// The TraCI API versions this client speaks.
pub const SUPPORTED_API: i32 = TRACI_VERSION as i32;

/// How often a launch retries on a fresh port when SUMO loses the race for its port.
const PORT_ATTEMPTS: usize = 5;

#[derive(Debug, Clone)]
pub struct ConnectOptions {
    /// How long to keep trying to connect to a SUMO started by hand.
    pub connect_within: Duration,
    /// How long a SUMO that cosim started may take to load its network and listen, while it
    /// lives (it exits with its error if it cannot): generous, for oversubscribed nodes.
    pub launch_within: Duration,
    /// Pause between connection attempts.
    pub retry_every: Duration,
    /// How long to wait for any one reply after the handshake (a step may take long);
    /// `Duration::MAX` waits for ever (sumo-gui, which a person may pause).
    pub reply_timeout: Duration,
    /// How long to wait for the answer to the version handshake. A SUMO that accepted a client
    /// answers it at once; a peer that accepts and stays silent is not serving TraCI to us.
    pub handshake_timeout: Duration,
}

impl Default for ConnectOptions {
    fn default() -> Self {
        ConnectOptions {
            connect_within: Duration::from_secs(30),
            launch_within: Duration::from_secs(600),
            retry_every: Duration::from_millis(20),
            reply_timeout: Duration::from_secs(60),
            handshake_timeout: Duration::from_secs(5),
        }
    }
}

pub struct Client {
    /// The SUMO this client started, if it did; killed when the client is dropped, before the
    /// connection closes (fields drop in this order), so that a SUMO left without a close
    /// does not log the lost peer as an error.
    process: Option<SumoProcess>,
    conn: Connection,
    api_version: i32,
    sumo_version: String,
    /// Set by the first fatal error of a round trip: the client is unusable from then on.
    given_up: Option<String>,
}

impl Client {
    /// Connects to a SUMO that is already serving TraCI at `addr` (e.g. sumo-gui started by
    /// hand with `--remote-port`).
    pub async fn connect(addr: SocketAddr, options: &ConnectOptions) -> Result<Client, FatalError> {
        let stream = connect_with_retries(addr, options, None).await?;
        Client::handshake(stream, options, None).await
    }

    /// Starts `sumo` (the sumo or sumo-gui binary) with `args` on a free port and connects to
    /// it, and to no one else ([`Client::launch_on`]). When SUMO loses the race for its port to
    /// another process, it retries on a fresh one.
    pub async fn launch(
        sumo: &Path,
        args: &SumoArgs,
        options: &ConnectOptions,
    ) -> Result<Client, FatalError> {
        let mut last = None;
        for _ in 0..PORT_ATTEMPTS {
            match Client::launch_on(sumo, args, free_port()?, options).await {
                Ok(client) => return Ok(client),
                Err(FatalError::Process(ProcessError::Exited { tail, .. }))
                    if tail.contains("Address already in use")
                        || tail.contains("Unable to create listening socket") =>
                {
                    tracing::debug!("SUMO lost the race for its port; retrying on another");
                    last = Some(tail);
                }
                Err(e) => return Err(e),
            }
        }
        Err(FatalError::Protocol {
            peer: None,
            detail: format!(
                "SUMO could not bind a port in {PORT_ATTEMPTS} attempts: {}",
                last.unwrap_or_default()
            ),
        })
    }

    /// Starts `sumo` with `args` serving TraCI on `port`, and connects once the port's
    /// listening socket is that SUMO's own (never to another process that took the port:
    /// SUMO then exits, unable to bind it, and the error says so). It waits while SUMO
    /// lives, up to `launch_within`; the handshake may then take as long as any reply.
    pub async fn launch_on(
        sumo: &Path,
        args: &SumoArgs,
        port: u16,
        options: &ConnectOptions,
    ) -> Result<Client, FatalError> {
        let mut process = SumoProcess::spawn(sumo, args, port)?;
        let stream = connect_to_own(&mut process, options).await?;
        let ours = ConnectOptions {
            handshake_timeout: options.handshake_timeout.max(options.reply_timeout),
            ..options.clone()
        };
        Client::handshake(stream, &ours, Some(process)).await
    }

    async fn handshake(
        stream: TcpStream,
        options: &ConnectOptions,
        process: Option<SumoProcess>,
    ) -> Result<Client, FatalError> {
        let conn = Connection::new(stream, options.handshake_timeout)?;
        let peer = conn.peer();
        let mut client =
            Client { conn, api_version: 0, sumo_version: String::new(), process, given_up: None };
        let not_sumo = |detail: String| FatalError::NotSumo { peer, detail };
        let mut batch = Batch::new();
        let slot = batch.command(control::get_version(), control::decode_version);
        let replies = match client.execute(batch).await {
            Ok(replies) => replies,
            Err(FatalError::Protocol { detail, .. }) => return Err(not_sumo(detail)),
            Err(FatalError::Timeout { timeout, .. }) => {
                return Err(FatalError::NoHandshake { peer, timeout });
            }
            Err(e) => return Err(e),
        };
        client.conn.set_timeout(options.reply_timeout);
        let (api, version) = replies.take(&slot).map_err(|e| not_sumo(e.to_string()))?;
        if api != SUPPORTED_API {
            return Err(FatalError::Version {
                peer,
                found: api,
                sumo: version,
                supported: SUPPORTED_API,
            });
        }
        tracing::debug!(%peer, api, %version, "connected to SUMO");
        client.api_version = api;
        client.sumo_version = version;
        Ok(client)
    }

    pub fn api_version(&self) -> i32 {
        self.api_version
    }

    /// SUMO's own version text, e.g. "SUMO 1.28.0".
    pub fn sumo_version(&self) -> &str {
        &self.sumo_version
    }

    pub fn peer(&self) -> SocketAddr {
        self.conn.peer()
    }

    /// The SUMO process this client started, if any.
    pub fn process(&mut self) -> Option<&mut SumoProcess> {
        self.process.as_mut()
    }

    pub fn set_reply_timeout(&mut self, timeout: Duration) {
        self.conn.set_timeout(timeout);
    }

    /// Sends every command of `batch` in one message and reads all their replies. After a
    /// fatal error (a timeout, a broken reply) the stream is out of step, so every later call
    /// fails with [`FatalError::GivenUp`].
    pub async fn execute(&mut self, batch: Batch) -> Result<Replies, FatalError> {
        if let Some(first) = &self.given_up {
            return Err(FatalError::GivenUp { first: first.clone() });
        }
        let peer = self.conn.peer();
        let result = match self.conn.round_trip(batch.message.freeze()).await {
            Ok(message) => Replies::read(message.freeze(), batch.commands, peer),
            Err(e) => Err(e),
        };
        if let Err(e) = &result {
            self.given_up = Some(e.to_string());
        }
        result
    }

    /// Reads one variable.
    pub async fn get<T>(&mut self, get: Get<T>) -> Result<T, Error> {
        let mut batch = Batch::new();
        let slot = batch.get(get);
        self.execute(batch).await?.take(&slot)
    }

    /// Changes one variable.
    pub async fn set(&mut self, set: Set) -> Result<(), Error> {
        let mut batch = Batch::new();
        let slot = batch.set(set);
        self.execute(batch).await?.take(&slot)
    }

    /// Advances the simulation to `target_time` seconds (0: one step), running as many
    /// internal steps as that takes in one command, and returns every subscription's results.
    pub async fn step(&mut self, target_time: f64) -> Result<Vec<SubscriptionResult>, Error> {
        let mut batch = Batch::new();
        let slot = batch.push(control::simulation_step(target_time));
        let replies = self.execute(batch).await?;
        replies.take(&slot)?;
        Ok(replies.into_subscriptions())
    }

    /// Subscribes (variables, or a context with its filters) and returns the current values.
    pub async fn subscribe(
        &mut self,
        subscription: &Subscription,
    ) -> Result<Option<SubscriptionResult>, Error> {
        let mut batch = Batch::new();
        let slots = batch.subscribe(subscription);
        let replies = self.execute(batch).await?;
        for slot in &slots {
            replies.take(slot)?;
        }
        Ok(replies.into_subscriptions().pop())
    }

    /// Replaces the simulation by a new one started with `args` (SUMO's options, as on its
    /// command line). Subscriptions end with the old simulation.
    pub async fn load(&mut self, args: &[String]) -> Result<(), Error> {
        let mut batch = Batch::new();
        let slot = batch.push(control::load(args));
        self.execute(batch).await?.take(&slot)
    }

    /// Sets this client's position among several clients.
    pub async fn set_order(&mut self, order: i32) -> Result<(), Error> {
        let mut batch = Batch::new();
        let slot = batch.push(control::set_order(order));
        self.execute(batch).await?.take(&slot)
    }

    /// Ends the simulation and the connection; a SUMO this client started then exits.
    pub async fn close(mut self) -> Result<(), Error> {
        let result = self.send_close().await;
        // SUMO exits by itself after a close; give it a moment before the kill on drop.
        self.await_exit(Some(Duration::from_secs(2))).await;
        result
    }

    /// Ends the simulation and the connection, then waits as long as it takes for the SUMO
    /// this client started to exit by itself: a sumo-gui without `--quit-on-end` keeps its
    /// final state on screen until a person closes its window.
    pub async fn close_and_await_exit(mut self) -> Result<(), Error> {
        let result = self.send_close().await;
        self.await_exit(None).await;
        result
    }

    async fn send_close(&mut self) -> Result<(), Error> {
        let mut batch = Batch::new();
        let slot = batch.push(control::close());
        self.execute(batch).await.map_err(Error::from).and_then(|r| r.take(&slot))
    }

    /// Waits until the SUMO this client started has exited, at most `within` (if given).
    async fn await_exit(&mut self, within: Option<Duration>) {
        let Some(process) = self.process.as_mut() else { return };
        let deadline = within.map(|d| Instant::now() + d);
        while process.exited().is_none() && deadline.is_none_or(|d| Instant::now() < d) {
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
    }
}

/// Connects to the SUMO `process` once it listens, to it alone: until the port's listening
/// socket is the process's own, the client waits (while SUMO lives, up to `launch_within`),
/// never connecting where another process holds the port. Where the system does not tell
/// who holds a port, it connects with retries as to a SUMO started by hand.
async fn connect_to_own(
    process: &mut SumoProcess,
    options: &ConnectOptions,
) -> Result<TcpStream, FatalError> {
    let (started, addr) = (Instant::now(), process.address());
    let mut squatter = None;
    loop {
        if let Some(exited) = process.exited() {
            return Err(FatalError::Process(exited));
        }
        match holder_of(process.port(), process.pid()) {
            Holder::That => {
                return TcpStream::connect(addr).await.map_err(|source| FatalError::Connect {
                    addr,
                    waited: started.elapsed(),
                    source,
                });
            }
            Holder::Unknown => return connect_with_retries(addr, options, Some(process)).await,
            Holder::Another { uid, .. } => squatter = Some(uid),
            Holder::Nobody => {}
        }
        if started.elapsed() >= options.launch_within {
            return Err(match squatter {
                Some(uid) => FatalError::Squatted { port: process.port(), uid },
                None => FatalError::Connect {
                    addr,
                    waited: started.elapsed(),
                    source: std::io::Error::new(
                        std::io::ErrorKind::TimedOut,
                        "the SUMO cosim started is alive but has not listened on its port",
                    ),
                },
            });
        }
        tokio::time::sleep(options.retry_every).await;
    }
}

async fn connect_with_retries(
    addr: SocketAddr,
    options: &ConnectOptions,
    mut process: Option<&mut SumoProcess>,
) -> Result<TcpStream, FatalError> {
    let started = Instant::now();
    loop {
        match TcpStream::connect(addr).await {
            Ok(stream) => return Ok(stream),
            Err(source) => {
                if let Some(exited) = process.as_deref_mut().and_then(SumoProcess::exited) {
                    return Err(FatalError::Process(exited));
                }
                if started.elapsed() >= options.connect_within {
                    return Err(FatalError::Connect { addr, waited: started.elapsed(), source });
                }
                tokio::time::sleep(options.retry_every).await;
            }
        }
    }
}

/// What one command of a batch returns, read from the replies by [`Replies::take`].
pub struct Slot<T> {
    index: usize,
    decode: Decoder<T>,
}

/// Several commands to send in one message.
#[derive(Default)]
pub struct Batch {
    message: BytesMut,
    commands: Vec<Command>,
}

impl Batch {
    pub fn new() -> Batch {
        Batch::default()
    }

    pub fn len(&self) -> usize {
        self.commands.len()
    }

    pub fn is_empty(&self) -> bool {
        self.commands.is_empty()
    }

    /// Adds any command; its slot reports only its status.
    pub fn push(&mut self, command: Command) -> Slot<()> {
        self.command(command, |_| Ok(()))
    }

    /// Adds any command whose response body `decode` reads.
    pub fn command<T>(&mut self, command: Command, decode: Decoder<T>) -> Slot<T> {
        self.message.extend_from_slice(&command.bytes);
        self.commands.push(Command { bytes: BytesMut::new(), ..command });
        Slot { index: self.commands.len() - 1, decode }
    }

    pub fn get<T>(&mut self, get: Get<T>) -> Slot<T> {
        self.command(get.command, get.decode)
    }

    pub fn set(&mut self, set: Set) -> Slot<()> {
        self.push(set.command)
    }

    /// The subscribe command and its filters; the current values go to
    /// [`Replies::subscriptions`].
    pub fn subscribe(&mut self, subscription: &Subscription) -> Vec<Slot<()>> {
        subscription.commands().into_iter().map(|c| self.push(c)).collect()
    }
}

struct Reply {
    status: Status,
    /// The response command's body (getters), as a range of the message.
    body: Option<Range<usize>>,
}

/// The replies to one batch.
pub struct Replies {
    message: Bytes,
    commands: Vec<Command>,
    replies: Vec<Reply>,
    subscriptions: Vec<SubscriptionResult>,
    peer: SocketAddr,
}

impl Replies {
    fn read(
        message: Bytes,
        commands: Vec<Command>,
        peer: SocketAddr,
    ) -> Result<Replies, FatalError> {
        let protocol = |detail: String| FatalError::Protocol { peer: Some(peer), detail };
        let decode = |e| FatalError::decode(peer, e);
        let mut r = Reader::new(&message);
        let mut replies = Vec::with_capacity(commands.len());
        let mut subscriptions = Vec::new();
        for command in &commands {
            let status = codec::read_status(&mut r).map_err(decode)?;
            if status.command != command.id {
                return Err(protocol(format!(
                    "answer for command 0x{:02x} where 0x{:02x} was asked",
                    status.command, command.id
                )));
            }
            let mut body = None;
            if status.is_ok() {
                match command.expect {
                    Expect::Status => {}
                    Expect::Response(expected) => {
                        let (id, response) = r.command().map_err(decode)?;
                        if id != expected {
                            return Err(protocol(format!(
                                "response 0x{id:02x} where 0x{expected:02x} was expected"
                            )));
                        }
                        body = Some(response.span());
                    }
                    Expect::Subscription => subscriptions.push(read_subscription(&mut r, peer)?),
                    Expect::Step => {
                        let n = r.int().map_err(decode)?;
                        // Each response takes at least 6 bytes: a count the rest cannot hold is a lie.
                        if n < 0 || n as usize > r.remaining() / 6 {
                            return Err(protocol(format!(
                                "simulationStep announces {n} subscription responses"
                            )));
                        }
                        subscriptions.reserve(n as usize);
                        for _ in 0..n {
                            subscriptions.push(read_subscription(&mut r, peer)?);
                        }
                    }
                }
            }
            replies.push(Reply { status, body });
        }
        r.finish("the last reply").map_err(decode)?;
        Ok(Replies { message, commands, replies, subscriptions, peer })
    }

    /// SUMO's refusal of command `index`, if it refused.
    fn refusal(&self, index: usize) -> Option<CommandError> {
        let (command, reply) = (&self.commands[index], &self.replies[index]);
        (!reply.status.is_ok()).then(|| CommandError {
            command: command.id,
            variable: command.variable,
            object: command.object.clone(),
            status: reply.status.result,
            message: reply.status.description.clone(),
        })
    }

    /// The first refusal among all the replies, if any (SUMO ran every command regardless).
    pub fn all_ok(&self) -> Result<(), Error> {
        match (0..self.replies.len()).find_map(|i| self.refusal(i)) {
            Some(e) => Err(Error::Command(e)),
            None => Ok(()),
        }
    }

    /// The result of the command behind `slot`: its value, or SUMO's refusal.
    pub fn take<T>(&self, slot: &Slot<T>) -> Result<T, Error> {
        if let Some(e) = self.refusal(slot.index) {
            return Err(Error::Command(e));
        }
        let (command, reply) = (&self.commands[slot.index], &self.replies[slot.index]);
        let Some(body) = reply.body.clone() else {
            return (slot.decode)(&mut Reader::new(&[]))
                .map_err(|e| FatalError::decode(self.peer, e).into());
        };
        let bytes = &self.message[body.clone()];
        let mut r = Reader::new(bytes);
        let value = match command.expect {
            // A get response: [var][object id][value]; check it answers what was asked.
            Expect::Response(_) if command.variable.is_some() => {
                let var = r
                    .ubyte()
                    .and_then(|v| Ok((v, r.string()?)))
                    .map_err(|e| FatalError::decode(self.peer, e))?;
                if var.0 != command.variable.unwrap_or_default() || var.1 != command.object {
                    return Err(FatalError::Protocol {
                        peer: Some(self.peer),
                        detail: format!(
                            "answer for variable 0x{:02x} of {:?} where 0x{:02x} of {:?} was asked",
                            var.0,
                            var.1,
                            command.variable.unwrap_or_default(),
                            command.object
                        ),
                    }
                    .into());
                }
                (slot.decode)(&mut r)
            }
            _ => (slot.decode)(&mut r),
        };
        let value = value.map_err(|e| FatalError::decode(self.peer, e))?;
        r.finish("a response").map_err(|e| FatalError::decode(self.peer, e))?;
        Ok(value)
    }

    /// Every subscription result in the replies, in order.
    pub fn subscriptions(&self) -> &[SubscriptionResult] {
        &self.subscriptions
    }

    pub fn into_subscriptions(self) -> Vec<SubscriptionResult> {
        self.subscriptions
    }
}

fn read_subscription(
    r: &mut Reader<'_>,
    peer: SocketAddr,
) -> Result<SubscriptionResult, FatalError> {
    let (id, mut body) = r.command().map_err(|e| FatalError::decode(peer, e))?;
    if !codec::is_variable_subscription_response(id) && !codec::is_context_subscription_response(id)
    {
        return Err(FatalError::Protocol {
            peer: Some(peer),
            detail: format!("0x{id:02x} is not a subscription response"),
        });
    }
    codec::read_subscription(id, &mut body).map_err(|e| FatalError::decode(peer, e))
}
