/* redis_scripts.c - the Lua scripts the server sends to Redis (EVAL), each
 * with its caller, KEYS, ARGV and reply in the comment above it.  A script
 * runs atomically: no other client sees it half done.  See
 * redis_scripts.h. */
#include "redis_scripts.h"

/* ADMIT_LUA (redis_jobs_submit): publishes a job whose points were staged
 * in staging:<id>, atomically against the caps, so that no dispatcher ever
 * sees a job with part of its points and a failed submission holds no
 * slot.  First the client's unfinished jobs (forgetting ended ones)
 * against its cap; with ARGV 8 = 1 (the check before staging) that is all.
 * Then the staged points are counted, the kept jobs (forgetting expired
 * ones) checked against max_kept, making room by deleting the finished
 * job that ended first, the client's own first (as the in-memory store
 * does: one client's submissions do not erase another's results while
 * it has finished jobs of its own); then the staged stream becomes
 * points:<id> with its group "workers", the record is written, the id
 * joins the active set and `submitted` wakes the idle dispatchers.  Every
 * key it writes gets an expiry; the shared ones (jobs, active, submitted)
 * are pushed out to expire_s at least.
 *   KEYS  1 jobs zset, 2 client:<c> set, 3 job:<id> hash, 4 points:<id>,
 *         5 staging:<id>
 *   ARGV  1 id, 2 max_kept, 3 max_per_client (0: no cap), 4 created (Unix
 *         s), 5 expire_s, 6 client, 7 points, 8 1: check the client's cap
 *         only, 9... the record's field/value pairs
 *   Reply 0 admitted (or would be); -1 the client's cap is reached, -2 the
 *         kept jobs are all unfinished, -3 the staged points are not all
 *         there (for each, nothing is written and the staging is deleted) */
const char ADMIT_LUA[] =
    "local P='" RK_PREFIX "'\n"
    "local function st(id) return redis.call('HGET',P..'job:'..id,'status') end\n"
    "local function refuse(code) redis.call('DEL',KEYS[5]) return code end\n"
    "local n=0\n"
    "for _,id in ipairs(redis.call('SMEMBERS',KEYS[2])) do\n"
    "  if st(id)=='queued' then n=n+1 else redis.call('SREM',KEYS[2],id) end end\n"
    "if tonumber(ARGV[3])>0 and n>=tonumber(ARGV[3]) then return refuse(-1) end\n"
    "if ARGV[8]=='1' then return 0 end\n"
    "if redis.call('XLEN',KEYS[5])~=tonumber(ARGV[7]) then return refuse(-3) end\n"
    "local max=tonumber(ARGV[2])\n"
    "if redis.call('ZCARD',KEYS[1])>=max then\n"
    "  local victim,vown,vt=nil,0,0\n"
    "  for _,id in ipairs(redis.call('ZRANGE',KEYS[1],0,-1)) do\n"
    "    local h=redis.call('HMGET',P..'job:'..id,'status','finished','client')\n"
    "    if not h[1] then redis.call('ZREM',KEYS[1],id)\n"
    "    elseif h[1]~='queued' then\n"
    "      local f,own=tonumber(h[2]) or 0,(h[3]==ARGV[6]) and 1 or 0\n"
    "      if not victim or own>vown or (own==vown and f<vt) then victim,vown,vt=id,own,f end end end\n"
    "  if redis.call('ZCARD',KEYS[1])>=max then\n"
    "    if not victim then return refuse(-2) end\n"
    "    redis.call('DEL',P..'job:'..victim,P..'cells:'..victim,P..'seen:'..victim,P..'points:'..victim)\n"
    "    redis.call('ZREM',KEYS[1],victim) end end\n"
    "redis.call('RENAME',KEYS[5],KEYS[4])\n"
    "redis.call('XGROUP','CREATE',KEYS[4],'" RK_GROUP "','0')\n"
    "redis.call('HSET',KEYS[3],unpack(ARGV,9))\n"
    "redis.call('ZADD',KEYS[1],ARGV[4],ARGV[1])\n"
    "redis.call('SADD',KEYS[2],ARGV[1])\n"
    "redis.call('SADD','" RK_ACTIVE "',ARGV[1])\n"
    "redis.call('XADD','" RK_SUBMITTED "','MAXLEN','~','64','*','j',ARGV[1])\n"
    "for i=2,4 do redis.call('EXPIRE',KEYS[i],ARGV[5]) end\n"
    "for _,k in ipairs({KEYS[1],'" RK_ACTIVE "','" RK_SUBMITTED "'}) do\n"
    "  if redis.call('TTL',k)<tonumber(ARGV[5]) then redis.call('EXPIRE',k,ARGV[5]) end end\n"
    "return 0\n";

/* DROP_LUA (redis_jobs_submit): deletes every trace of a job whose
 * submission failed after ADMIT_LUA may have run (its reply was lost): the
 * client was answered 503 and never saw the id, so nothing may keep it,
 * least of all a slot of its client's.
 *   KEYS  1 job:<id>, 2 cells:<id>, 3 seen:<id>, 4 points:<id>,
 *         5 staging:<id>, 6 jobs zset
 *   ARGV  1 id
 *   Reply 1 there was a record, 0 none */
const char DROP_LUA[] =
    "local c=redis.call('HGET',KEYS[1],'client')\n"
    "redis.call('DEL',KEYS[1],KEYS[2],KEYS[3],KEYS[4],KEYS[5])\n"
    "redis.call('ZREM',KEYS[6],ARGV[1])\n"
    "redis.call('SREM','" RK_ACTIVE "',ARGV[1])\n"
    "if not c then return 0 end\n"
    "redis.call('SREM','" RK_PREFIX "client:'..c,ARGV[1])\n"
    "return 1\n";

/* REQUEUE_LUA (the dispatcher's hand-back at a graceful stop): each entry
 * this replica still holds is acknowledged and deleted, and its point
 * added again as a new entry, which any replica reads at once (XREADGROUP
 * '>') with a delivery count of 0: a stop is not a lost delivery, so
 * rolling restarts never fail a job with point_lost.  An entry no longer
 * pending here (claimed by another, or its job ended) is left alone.
 *   KEYS  1 points:<id>
 *   ARGV  1 id, then per point its entry id and k
 *   Reply how many points were handed back */
const char REQUEUE_LUA[] =
    "local n=0\n"
    "for i=2,#ARGV-1,2 do\n"
    "  if redis.call('XACK',KEYS[1],'" RK_GROUP "',ARGV[i])==1 then\n"
    "    redis.call('XDEL',KEYS[1],ARGV[i])\n"
    "    redis.call('XADD',KEYS[1],'*','j',ARGV[1],'k',ARGV[i+1])\n"
    "    n=n+1 end end\n"
    "if n>0 then redis.call('XADD','" RK_SUBMITTED "','MAXLEN','~','64','*','j',ARGV[1]) end\n"
    "return n\n";

/* END_LUA (redis_job_end): ends a queued job as failed or cancelled; its
 * points not yet computed go with its stream, and it leaves the active set
 * and its client's set.
 *   KEYS  1 job:<id> hash, 2 cells:<id>, 3 seen:<id>, 4 points:<id>
 *   ARGV  1 id, 2 status, 3 ttl_s (for KEYS 1-3), 4 finished (Unix s),
 *         5... field/value pairs to add (err_*), if any
 *   Reply 1 ended by this call, 0 not queued (ended already, or unknown) */
const char END_LUA[] =
    "if redis.call('HGET',KEYS[1],'status')~='queued' then return 0 end\n"
    "local c=redis.call('HGET',KEYS[1],'client')\n"
    "redis.call('HSET',KEYS[1],'status',ARGV[2],'finished',ARGV[4])\n"
    "if #ARGV>4 then redis.call('HSET',KEYS[1],unpack(ARGV,5)) end\n"
    "for i=1,3 do redis.call('EXPIRE',KEYS[i],ARGV[3]) end\n"
    "redis.call('DEL',KEYS[4])\n"
    "redis.call('SREM','" RK_ACTIVE "',ARGV[1])\n"
    "redis.call('SREM','" RK_PREFIX "client:'..c,ARGV[1])\n"
    "return 1\n";

/* SPOIL_LUA (redis_jobs_result): a done job whose cells fail the check on
 * reading ends failed, with the reason, for every replica's clients.
 *   KEYS  1 job:<id>
 *   ARGV  1 err_status, 2 err_code, 3 err_field, 4 err_msg
 *   Reply 1 changed, 0 not done (nothing changed) */
const char SPOIL_LUA[] =
    "if redis.call('HGET',KEYS[1],'status')~='done' then return 0 end\n"
    "redis.call('HSET',KEYS[1],'status','failed','err_status',ARGV[1],'err_code',ARGV[2],'err_field',ARGV[3],"
    "'err_msg',ARGV[4])\n"
    "return 1\n";

/* FORGET_LUA (redis_jobs_cancel): a DELETE of a job that has ended deletes
 * its keys; a queued one is left to END_LUA.
 *   KEYS  1 job:<id> hash, 2 cells:<id>, 3 seen:<id>, 4 points:<id> (gone
 *         already, unless the record was odd), 5 jobs zset
 *   ARGV  1 id
 *   Reply 1 it had ended and is forgotten, 0 it is queued (nothing
 *         changed), -1 unknown */
const char FORGET_LUA[] =
    "local s=redis.call('HGET',KEYS[1],'status')\n"
    "if not s then return -1 end\n"
    "if s=='queued' then return 0 end\n"
    "redis.call('DEL',KEYS[1],KEYS[2],KEYS[3],KEYS[4])\n"
    "redis.call('ZREM',KEYS[5],ARGV[1])\n"
    "return 1\n";

/* CELLS_LUA (the writer's write_cells): writes the cells of n computed
 * points and acknowledges each (XACK, XDEL) after its writes: Redis does
 * not undo a script that fails midway, so a point whose write failed stays
 * pending and is written again, never lost.  cells:<id> and seen:<id>,
 * created by the first point, get the job record's expiry.  A job's last
 * point ends it done and drops its stream.  Then, in the same round trip, reads up to
 * ARGV 1 new entries of KEYS 1 for the reader (pcall: a missing group
 * comes back as an error in the reply, not thrown).
 *   KEYS  1 the stream to read next, then per point (4 each) job:<id>,
 *         cells:<id>, seen:<id>, points:<id>
 *   ARGV  1 count to read (0: none), 2 consumer, 3 ttl_s, 4 now (Unix s),
 *         then per point (5 each) byte offset, cells (binary), k, id, entry
 *   Reply an array: per point -1 (job not queued: acknowledged, nothing
 *         written), 0 (counted before: the same bytes written again),
 *         1 (counted), 2 (the job's last point: it is done); then, if
 *         ARGV 1 > 0, XREADGROUP's reply */
const char CELLS_LUA[] =
    "local function ack(st,entry)\n"
    "  redis.call('XACK',st,'" RK_GROUP "',entry)\n"
    "  redis.call('XDEL',st,entry)\n"
    "end\n"
    "local function cell(h,cs,sn,st,off,bytes,k,id,entry)\n"
    "  if redis.call('HGET',h,'status')~='queued' then ack(st,entry) return -1 end\n"
    "  redis.call('SETRANGE',cs,off,bytes)\n"
    "  local seen=redis.call('SETBIT',sn,k,1)\n"
    "  if redis.call('TTL',cs)<0 or redis.call('TTL',sn)<0 then\n" /* created just now: the job's expiry */
    "    local t=redis.call('TTL',h) if t>0 then redis.call('EXPIRE',cs,t) redis.call('EXPIRE',sn,t) end end\n"
    "  if seen==1 then ack(st,entry) return 0 end\n"
    "  local more=redis.call('HINCRBY',h,'done',1)<tonumber(redis.call('HGET',h,'points'))\n"
    "  ack(st,entry)\n"
    "  if more then return 1 end\n"
    "  local c=redis.call('HGET',h,'client')\n"
    "  redis.call('HSET',h,'status','done','finished',ARGV[4])\n"
    "  for _,key in ipairs({h,cs,sn}) do redis.call('EXPIRE',key,ARGV[3]) end\n"
    "  redis.call('DEL',st)\n"
    "  redis.call('SREM','" RK_ACTIVE "',id)\n"
    "  redis.call('SREM','" RK_PREFIX "client:'..c,id)\n"
    "  return 2\n"
    "end\n"
    "local out={}\n"
    "for i=1,(#KEYS-1)/4 do\n"
    "  local K,A=1+4*(i-1),4+5*(i-1)\n"
    "  out[i]=cell(KEYS[K+1],KEYS[K+2],KEYS[K+3],KEYS[K+4],ARGV[A+1],ARGV[A+2],ARGV[A+3],ARGV[A+4],ARGV[A+5])\n"
    "end\n"
    "if tonumber(ARGV[1])>0 then\n"
    "  out[#out+1]=redis.pcall('XREADGROUP','GROUP','" RK_GROUP "',ARGV[2],'COUNT',ARGV[1],'STREAMS',KEYS[1],'>')\n"
    "end\n"
    "return out\n";

/* ACK_LUA (redis_entry_ack): drops one entry of a points stream without
 * writing, acknowledged and deleted in one round trip.
 *   KEYS  1 points:<id>
 *   ARGV  1 the entry's id
 *   Reply XDEL's count (1, or 0 if it was gone); the caller needs only
 *         an answer */
const char ACK_LUA[] = "redis.call('XACK',KEYS[1],'" RK_GROUP "',ARGV[1])\n"
                       "return redis.call('XDEL',KEYS[1],ARGV[1])\n";

/* ACTIVE_LUA (the watcher's refresh): the queued jobs, in one read.  Drops
 * the ids of ended and unknown jobs from the active set on the way.
 *   KEYS  1 the active set
 *   ARGV  none
 *   Reply {ok, lost}: ok the queued jobs whose stream is there, sorted by
 *         id; lost the queued jobs whose stream is gone (Redis lost it) */
const char ACTIVE_LUA[] =
    "local ok,lost={},{}\n"
    "for _,id in ipairs(redis.call('SMEMBERS',KEYS[1])) do\n"
    "  if redis.call('HGET','" RK_PREFIX "job:'..id,'status')~='queued' then redis.call('SREM',KEYS[1],id)\n"
    "  elseif redis.call('EXISTS','" RK_PREFIX "points:'..id)==1 then ok[#ok+1]=id\n"
    "  else lost[#lost+1]=id end end\n"
    "table.sort(ok)\n"
    "return {ok,lost}\n";
